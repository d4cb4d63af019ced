objects:
  - model: ../model_stub.yaml
recognition:
  high_threshold: 3
  low_threshold: 4
