# A misspelt extraction key.
name: bad_extraction_key
mesh: open_box.stl
density: 2700
extraction:
  coplanar_gaps: 0.003
