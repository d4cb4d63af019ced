# The paper's experiment (§8, Figs. 12 and 16): three castings; object 3 lies flat on the floor,
# object 1 rests on its edge (the highest part, so the planner tries it first), object 2 lies
# beside them. Object 3 shows only a small patch past object 1: recognition does not detect it
# but keeps a low peak, a possible object where it lies.
# Object ids are the drop.placed indices: placed[0] = the paper's object 1, [1] = object 2,
# [2] = object 3. The poses are drop poses; physics settles them.
# The gripper's fingertips reach 15 mm past the grasp centre (the default gripper 5 mm): the
# paper's gripper holds the casting by the two ends of its large cylinder (r = 20 mm), so its
# fingers cover most of each end face and sweep the space beside and below the part. Grasping
# object 1 then passes through the possible box on object 3 (rejected under detected+possible;
# under detected only the fingers hit object 3), and object 2 is picked.
# The layout was found by a seeded random search over drop poses of this kind (object 3 flat,
# object 1 dropped onto its edge, object 2 beside). With the 2×2-binned feature extraction the
# result holds at 7 of the sensor seeds 1-8: at seed 1 object 3 gives more low peaks, and a possible
# box on it also lies on object 2's grasp, so no pick is safe. The scene uses seed 2, the first
# seed at which it holds.
name: paper-experiment
seed: 2
objects:
  - model: ../models/casting/casting.yaml
    count: 3
sensor:
  preset: light-section
drop:
  layout: explicit
  placed:
    - {object: 0, position: [0.0243, 0.0351, 0.0661], rpy: [1.5813, 0.1503, 0.6980]}
    - {object: 0, position: [0.0399, -0.0318, 0.0978], rpy: [1.5549, 0.7997, 2.8367]}
    - {object: 0, position: [0.0315, 0.0251, 0.0210], rpy: [-1.5708, 0.0000, -1.9629]}
planning:
  condition: detected+possible
  arm: true
  gripper: {finger_reach: 0.015}
# The paper's result is a planning decision and an approach collision (object 1 rejected, object 2
# picked; under detected only the fingers meet object 3): the kinematic verdict judges exactly that,
# without the grip physics the paper did not model.
execution:
  mode: kinematic
loop:
  max_attempts: 3
