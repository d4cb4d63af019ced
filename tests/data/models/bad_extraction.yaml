# A negative gap tolerance: rejected when the file is read.
name: bad_extraction
mesh: open_box.stl
density: 2700
extraction:
  coplanar_angle: 0.02
  coplanar_gap: -0.001
