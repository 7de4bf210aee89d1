name: four-bar-and-coaxial-pair
description: >-
  A four-bar beside two bars u, w on one ground pin E (ground, u, w) joined by
  F: u and w turn together about E, F never moves (F = 2).
links: {ground: {}, crank: {}, coupler: {}, rocker: {}, u: {}, w: {}}
joints:
  A: {links: [ground, crank], at: [0, 0]}
  B: {links: [crank, coupler], at: [1, 2]}
  C: {links: [coupler, rocker], at: [4, 3]}
  D: {links: [rocker, ground], at: [4, 0]}
  E: {links: [ground, u, w], at: [8, 0]}
  F: {links: [u, w], at: [9, 2]}
