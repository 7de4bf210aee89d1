name: broken-leg
units: cm
links: {ground: {}, crank: {}, coupler: {}, rocker: {}}
joints:
  A: {links: [ground, crank], at: [0, 0]}
  B: {links: [crank, couplr], at: [0, 1]}
  C: {links: [coupler, rocker], at: [3, 3.5]}
  D: {links: [rocker, ground], at: [4, 0]}
