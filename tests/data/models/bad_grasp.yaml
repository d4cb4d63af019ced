name: bad_grasp
mesh: open_box.stl
density: 1000
grasps:
  - contact_a: [0, -0.015, 0]
    contact_b: [0, 0.015, 0]
    jaw_opening: 0.02
