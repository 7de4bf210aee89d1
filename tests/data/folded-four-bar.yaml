name: folded-four-bar
description: >-
  A change-point four-bar (crank 3 + rocker 2 = ground 4 + coupler 1) drawn with
  every pin on one line, the coupler folded back: singular there but mobile.
links:
  ground: {}
  crank: {}
  coupler: {}
  rocker: {}
joints:
  A: {links: [ground, crank], at: [0, 0]}
  B: {links: [crank, coupler], at: [3, 0]}
  C: {links: [coupler, rocker], at: [2, 0]}
  D: {links: [rocker, ground], at: [4, 0]}
