name: stretched-four-bar
description: >-
  A four-bar 1 + 1 + 1 = 3 with every pin on one line: rigid, although its
  loop-closure Jacobian loses rank there (the drawn pose moves instantaneously).
links:
  ground: {}
  crank: {}
  coupler: {}
  rocker: {}
joints:
  A: {links: [ground, crank], at: [0, 0]}
  B: {links: [crank, coupler], at: [1, 0]}
  C: {links: [coupler, rocker], at: [2, 0]}
  D: {links: [rocker, ground], at: [3, 0]}
