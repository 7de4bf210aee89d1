name: stretched-five-bar
description: a five-bar 1 + 2 + 1 + 1 = 5 drawn fully stretched, rigid
links:
  ground: {}
  a: {}
  b: {}
  c: {}
  d: {}
joints:
  A: {links: [ground, a], at: [0, 0]}
  B: {links: [a, b], at: [1, 0]}
  C: {links: [b, c], at: [3, 0]}
  D: {links: [c, d], at: [4, 0]}
  E: {links: [d, ground], at: [5, 0]}
