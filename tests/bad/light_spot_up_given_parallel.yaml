# bad input: a spot whose up is its direction
lights:
  - type: spot
    direction: [1, 1, 0]
    up: [2, 2, 0]
objects:
  - primitive: cube
