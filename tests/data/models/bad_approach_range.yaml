name: bad_approach_range
mesh: open_box.stl
density: 1000
grasps:
  - contact_a: [0, -0.015, 0]
    contact_b: [0, 0.015, 0]
    jaw_opening: 0.04
    approach_range: 0.5
