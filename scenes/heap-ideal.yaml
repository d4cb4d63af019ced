# 20 castings in a heap seen by an ideal range finder (no sensor effects): recognition's upper bound.
# Bin and camera as in default.yaml, so the two differ only in the sensor.
name: heap-ideal
seed: 1
bin:
  inner_size: [0.50, 0.40, 0.20]
  wall_thickness: 0.01
camera:
  width: 640
  height: 480
  fx: 800
  fy: 800
  position: [0.0, 0.0, 1.0]
objects:
  - model: ../models/casting/casting.yaml
    count: 20
sensor:
  preset: ideal
drop:
  layout: heap
planning:
  condition: detected+possible
  arm: false
