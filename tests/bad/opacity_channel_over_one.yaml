# bad input: coloured glass with an opacity above 1 in one channel
objects:
  - primitive: cube
    material:
      opacity: [0.5, 1.2, 0.5]
