name: right_units
mesh: part_100m.stl
scale: 0.001
density: 7200
