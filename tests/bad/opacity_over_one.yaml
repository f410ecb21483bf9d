# bad input: an opacity above 1 (kt = 1 - opacity would be negative)
objects:
  - primitive: cube
    material: {opacity: 1.5}
