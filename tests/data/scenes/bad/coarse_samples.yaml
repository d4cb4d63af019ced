objects:
  - model: ../model_stub.yaml
planning:
  sample_step: 0.01
