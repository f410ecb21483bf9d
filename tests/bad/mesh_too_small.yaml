# an icosphere 2e-30 across: it would render as an empty image
objects:
  - primitive: icosphere
    transform: {scale: [1e-30, 1e-30, 1e-30]}
