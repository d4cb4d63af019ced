name: both
mesh: open_box.stl
density: 1000
mass: 0.5
