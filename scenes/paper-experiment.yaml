# The paper's experiment (§8, Figs. 12 and 16): three castings, object 3 lying on the floor below
# object 2 (about 14 % of it visible), object 1 resting web-up beside them so its box top is the
# highest and the planner's ranking ("grasp the top object") tries it first.
# Object ids are the drop.placed indices: placed[0] = the paper's object 1, [1] = object 2,
# [2] = object 3. The poses are drop poses; physics settles them (object 1 falls from 9 cm).
# Known gap (see `binpick paper-experiment`): the possible box that rejects object 1 does not
# yet lie on object 3, and object 1's grasp does not physically reach object 3.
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
