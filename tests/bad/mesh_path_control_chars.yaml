# bad input: an escape sequence in a mesh path (it would retitle the terminal)
objects:
  - mesh: "meshes/\e]0;pwned\a.obj"
