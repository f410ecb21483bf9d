# bad input: every face of the PLY repeats a corner
objects:
  - mesh: meshes/repeated_corners.ply
