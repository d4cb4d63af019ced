# A symmetry inlier fraction below one half: rejected when the file is read.
name: bad_symmetry_fraction
mesh: open_box.stl
density: 2700
extraction:
  symmetry_inlier_fraction: 0.4
