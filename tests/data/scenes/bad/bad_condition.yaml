objects:
  - model: ../model_stub.yaml
planning:
  condition: everything
