# bad input: coloured glass takes three opacities (r, g, b)
objects:
  - primitive: cube
    material: {opacity: [0.5, 0.5]}
