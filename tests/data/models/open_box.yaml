# An open mesh: usable for recognition, refused as a dynamic body (no convex parts).
name: open_box
mesh: open_box.stl
density: 2700
