objects:
  - model: ../model_stub.yaml
seed: -3
