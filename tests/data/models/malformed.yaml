name: malformed
mesh: [open_box.stl
density: 1000
