# bad input: every face of the OBJ has zero area (collinear corners)
objects:
  - mesh: meshes/collinear.obj
