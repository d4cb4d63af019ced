objects:
  - model: ../model_stub.yaml
    cuont: 3
