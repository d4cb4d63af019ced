name: bad_grasp_quality
mesh: open_box.stl
density: 1000
grasps:
  - contact_a: [0, -0.015, 0]
    contact_b: [0, 0.015, 0]
    jaw_opening: 0.04
    quality: {score: 1.5, com_offset: 0, contact: 1, cone_margin: 0.4}
