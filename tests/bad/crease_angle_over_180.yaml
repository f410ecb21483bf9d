objects:
  - primitive: icosphere
    crease_angle: 200
