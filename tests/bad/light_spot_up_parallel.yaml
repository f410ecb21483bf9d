# bad input: a spot straight down with flaps and the default up [0, 1, 0]: no frame
lights:
  - type: spot
    direction: [0, -2, 0]
    flaps: {x: [-1, 1]}
objects:
  - primitive: cube
