# bad input: a quad 1e300 across (its triangulation overflows; no RuntimeWarning may print first)
objects:
  - mesh: meshes/quad_1e300.obj
