name: bad_override
mesh: open_box.stl
density: 1000
plane_overrides:
  - normal: [0.6, 0.8, 0]
    ignore: true
