name: placed-triangle
units: cm
links:
  ground: {}
  a: {}
  b: {}
joints:
  A: {links: [ground, a], at: [0, 0]}
  B: {links: [a, b], at: [1, 1]}
  C: {links: [ground, b], at: [2, 0]}
actuators:
  A: {range: [30, 60]}
  C: {range: [120, 150]}
