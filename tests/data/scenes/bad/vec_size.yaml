seed: 1
bin:
  inner_size: [0.4, 0.3]
objects:
  - model: ../model_stub.yaml
