objects:
  - model: ../model_stub.yaml
camera:
  fx: -1000
