name: rocker-driven-four-bar
description: a crank-rocker four-bar driven at its rocker, which turns through only part of a circle
links: {ground: {}, crank: {}, coupler: {}, rocker: {}}
joints:
  A: {links: [ground, crank], at: [0, 0]}
  B: {links: [crank, coupler], at: [0.5, 1]}
  C: {links: [coupler, rocker], at: [4, 3]}
  D: {links: [ground, rocker], at: [4, 0]}
actuators:
  D: {toward: C}
