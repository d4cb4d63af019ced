objects:
  - model: ../model_stub.yaml
sensor:
  preset: lidar
