# bad input: a cube 1e-80 across (culling underflows even in float64)
objects:
  - primitive: cube
    transform: {scale: 1.0e-80}
