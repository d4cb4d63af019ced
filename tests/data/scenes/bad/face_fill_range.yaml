objects:
  - model: ../model_stub.yaml
recognition:
  single_face:
    min_fill: 1.5
