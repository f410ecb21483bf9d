# bad input: an ASCII PLY with more face lines than its header counts
objects:
  - mesh: meshes/extra_lines.ply
