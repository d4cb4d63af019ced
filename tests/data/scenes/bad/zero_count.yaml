objects:
  - model: ../model_stub.yaml
    count: 0
