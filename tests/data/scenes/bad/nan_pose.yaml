objects:
  - model: ../model_stub.yaml
drop:
  layout: explicit
  placed:
    - object: 0
      position: [0, .nan, 0.1]
