name: missing_mesh
density: 1000
