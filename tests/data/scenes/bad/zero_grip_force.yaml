objects:
  - model: ../model_stub.yaml
planning:
  gripper: {grip_force: 0}
