# The paper's experiment (§8, Figs. 12 and 16): three castings, object 3 lying on the floor below
# object 2, object 1 dropped beside them (it falls over and settles on the floor).
# Object ids are the drop.placed indices: placed[0] = the paper's object 1, [1] = object 2,
# [2] = object 3. The poses are drop poses; physics settles them (object 1 falls from 9 cm).
# Known gap (see `binpick paper-experiment` and docs/RESULTS.md): recognition detects object 3 from
# its visible patches, and object 1 is picked; no layout tried so far reproduces Fig. 16, because
# the fingertips reach only 5 mm below the grasp centre and pass above object 3's box.
name: paper-experiment
seed: 1
objects:
  - model: ../models/casting/casting.yaml
    count: 3
sensor:
  preset: light-section
drop:
  layout: explicit
  placed:
    - {object: 0, position: [0.0100, -0.0009, 0.1090], rpy: [1.2401, 0.3420, 0.7649]}
    - {object: 0, position: [-0.0393, 0.0188, 0.0700], rpy: [-1.5402, 0.1698, 0.4284]}
    - {object: 0, position: [-0.0463, 0.0163, 0.0210], rpy: [1.7035, 0.0000, -3.1363]}
planning:
  condition: detected+possible
  arm: true
loop:
  max_attempts: 3
