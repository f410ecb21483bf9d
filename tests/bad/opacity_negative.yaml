# bad input: a negative opacity
materials:
  glass: {opacity: -0.2}
objects:
  - primitive: cube
    material: glass
