name: unknown_format
mesh: part.notamesh
density: 1000
