name: good
seed: 7
bin:
  inner_size: [0.4, 0.3, 0.2]
objects:
  - model: model_stub.yaml
    count: 3
camera:
  width: 320
  height: 240
  fx: 500
  fy: 500
  position: [0, 0, 1.0]
sensor:
  preset: ideal
  axial_noise: true
drop:
  layout: explicit
  placed:
    - object: 0
      position: [0.0, 0.0, 0.05]
      rpy: [0, 0, 1.57]
recognition:
  high_threshold: 6
planning:
  condition: detected
  arm: false
loop:
  max_attempts: 5
