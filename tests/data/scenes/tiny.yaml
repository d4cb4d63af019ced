# A small closed-loop scene for tests: 4 castings in a heap, ideal sensor, gripper-only planning.
name: tiny
seed: 3
objects:
  - model: ../../../models/casting/casting.yaml
    count: 4
sensor:
  preset: ideal
drop:
  layout: heap
  max_time: 3.0
planning:
  arm: false
loop:
  max_attempts: 8
