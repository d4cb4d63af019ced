# A 100 x 20 x 20 mm part whose file is in millimetres, loaded without scale: 0.001.
name: wrong_units
mesh: part_100m.stl
density: 7200
