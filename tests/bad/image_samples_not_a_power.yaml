# bad input: 9 samples per pixel (3 x 3: k must be a power of two)
image: {width: 64, height: 48,
        samples: 9}
objects:
  - primitive: cube
