# bad input: a field of view of 1e-300 degrees (1 / tan overflows the pixel coordinates)
camera: {eye: [0, 0, 3], look_at: [0, 0, 0], fov: 1.0e-300}
objects:
  - primitive: cube
