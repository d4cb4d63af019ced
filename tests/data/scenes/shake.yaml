# Closed-loop test of bin shaking: 12 castings in the default bin, so some frames have no safe
# straight-line pick (parts tilted against a wall); each such frame shakes the bin, at most twice.
name: shake
seed: 2
objects:
  - model: ../../../models/casting/casting.yaml
    count: 12
sensor:
  preset: ideal
drop:
  layout: heap
  max_time: 4.0
planning:
  arm: false
loop:
  max_attempts: 6
  max_shakes: 2
