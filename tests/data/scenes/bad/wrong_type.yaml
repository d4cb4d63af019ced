objects:
  - model: ../model_stub.yaml
recognition:
  high_threshold: five
