objects:
  - model: ../model_stub.yaml
planning:
  gripper: {finger_reach: -0.01}
