image: {width: 32, height: 24, samples: 4}
objects:
  - primitive: cube
    material: {opacity: 0.5}
