# Glass: a translucent sphere and cube (no refraction, no shadows: the over operator)
# in front of an opaque torus; try --hsr painter --stats, or any --hsr and --shade
image: {width: 160, height: 120, background: [0.05, 0.06, 0.1]}
camera: {eye: [0, 0.6, 4.2], look_at: [0, 0, 0], fov: 45}
lights:
  - {type: ambient, color: [0.3, 0.3, 0.3]}
  - {type: directional, direction: [-0.5, -0.7, -1], color: [0.8, 0.8, 0.8]}
  - {type: point, position: [2, 2, 3], color: [0.6, 0.6, 0.6]}
materials:
  glass: {color: [0.55, 0.8, 0.95], ka: 0.2, kd: 0.5, ks: 0.6, shininess: 60, opacity: 0.3}
  amber: {color: "#e0a030", ka: 0.2, kd: 0.7, ks: 0.3, opacity: 0.6}
  clay: {color: [0.8, 0.35, 0.25], ka: 0.2, kd: 0.7, ks: 0.2}
objects:
  - primitive: icosphere
    subdivisions: 3
    radius: 0.75
    material: glass
    transform: {translate: [-0.45, 0, 0.6]}
  - primitive: cube
    size: 0.9
    material: amber
    transform: {rotate: [25, 35, 0], translate: [0.7, -0.1, 0.2]}
  - primitive: torus
    major_radius: 1.2
    minor_radius: 0.3
    material: clay
    transform: {rotate: [20, 0, 0], translate: [0.1, 0.05, -1.1]}
