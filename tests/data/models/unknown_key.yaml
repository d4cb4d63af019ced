name: typo
mesh: open_box.stl
densty: 7200
