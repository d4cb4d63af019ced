# The paper's simulation (§7): 20 polyhedral blocks lying apart on the floor, every one at least
# partly visible (self-occlusion only), seen by the light-section range finder.
name: paper-sim20
seed: 1
# A wider, shallower tray than the default bin so 20 blocks fit apart and stay in view.
bin:
  inner_size: [0.56, 0.42, 0.08]
objects:
  - model: ../models/block/block.yaml
    count: 20
sensor:
  preset: light-section
drop:
  layout: paper-sim
planning:
  condition: detected+possible
  arm: false
# The paper's simulation counts features, votes and detections; no pick is judged by physics here.
execution:
  mode: kinematic
