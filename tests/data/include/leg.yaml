name: leg
description: a four-bar leg, its coupler carrying a foot
units: cm
links: {ground: {}, crank: {}, coupler: {}, rocker: {}}
joints:
  A: {links: [ground, crank], at: [0, 0]}
  B: {links: [crank, coupler], at: [0, 1]}
  C: {links: [coupler, rocker], at: [3, 3.5]}
  D: {links: [rocker, ground], at: [4, 0]}
points:
  foot: {link: coupler, at: [2, -2]}
actuators:
  A: {continuous: true}
