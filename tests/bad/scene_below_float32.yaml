# bad input: a cube 1e-14 across under --precision float32 (culling underflows)
objects:
  - primitive: cube
    transform: {scale: 1.0e-14}
