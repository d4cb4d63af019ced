objects:
  - model: ../model_stub.yaml
camera:
  position: [0, 0, 0.1]
