objects:
  - model: ../model_stub.yaml
execution:
  mode: dynamic
