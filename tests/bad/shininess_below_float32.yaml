# bad input: a shininess of 1e-300 under --precision float32 (the cast makes it 0)
objects:
  - primitive: cube
    material: {shininess: 1.0e-300}
