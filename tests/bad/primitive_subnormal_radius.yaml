image: {width: 64, height: 48}
objects:
  - primitive: icosphere
    radius: 1e-320
