# 8 castings in the default bin, light-section sensor, arm on: a sparser heap in which some
# straight vertical approaches exist, for the three-condition comparison (Figs. 7–9).
name: heap-sparse
seed: 1
objects:
  - model: ../models/casting/casting.yaml
    count: 8
sensor:
  preset: light-section
drop:
  layout: heap
planning:
  condition: detected+possible
  arm: true
