# The paper's simulation layout (scenes/paper-sim20.yaml) seen by an ideal range finder: the peer
# benchmark's block scene without sensor effects.
name: paper-sim20-ideal
seed: 1
# A wider, shallower tray than the default bin so 20 blocks fit apart and stay in view.
bin:
  inner_size: [0.56, 0.42, 0.08]
objects:
  - model: ../../../models/block/block.yaml
    count: 20
sensor:
  preset: ideal
drop:
  layout: paper-sim
planning:
  condition: detected+possible
  arm: false
