# The default scene (what `binpick run` uses with no argument): 20 castings dropped into the bin,
# the light-section range finder 1 m above the floor, the arm on, and the paper's method
# (environment information from detected + possible objects).
name: default
seed: 1
bin:
  inner_size: [0.40, 0.30, 0.20]
  wall_thickness: 0.01
objects:
  - model: ../models/casting/casting.yaml
    count: 20
camera:
  width: 640
  height: 480
  fx: 1000
  fy: 1000
  position: [0.0, 0.0, 1.0]
sensor:
  preset: light-section
drop:
  layout: heap
planning:
  condition: detected+possible
  arm: true
loop:
  max_attempts: 40
  max_consecutive_failures: 3
