objects:
  - model: ../model_stub.yaml
loop:
  max_shakes: -1
