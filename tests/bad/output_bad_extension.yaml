# bad input: -o out.gif
image: {width: 8, height: 8}
objects:
  - primitive: cube
