objects:
  - model: ../model_stub.yaml
drop:
  layout: explicit
