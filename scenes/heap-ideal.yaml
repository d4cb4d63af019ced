# 20 castings in a heap seen by an ideal range finder (no sensor effects): recognition's upper bound.
name: heap-ideal
seed: 1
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
