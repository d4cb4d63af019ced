name: bad_number
mesh: open_box.stl
density: heavy
