seed: 1
bin:
  scale: 0.001
objects:
  - model: ../model_stub.yaml
