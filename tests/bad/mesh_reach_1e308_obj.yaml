# bad input: a closed mesh 1e308 across (its volume, a . (b x c), overflows float64)
objects:
  - mesh: meshes/reach_1e308.obj
