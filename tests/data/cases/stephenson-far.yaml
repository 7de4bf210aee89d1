name: stephenson-far
links: {ground: {}, crank: {}, coupler: {}, rocker: {}, link5: {}, link6: {}}
joints:
  O2: {links: [ground, crank], at: [0, 0]}
  A: {links: [crank, coupler], at: [0.5, 1.2]}
  B: {links: [coupler, rocker], at: [2.5, 1.8]}
  O4: {links: [rocker, ground], at: [3, 0]}
  C: {links: [coupler, link5], at: [1.6, 2.8]}
  D: {links: [link5, link6], at: [-0.2, 3.0]}
  O6: {links: [ground, link6], at: [-1.5, 0.8]}
points:
  tracer: {link: link5, at: [0.7, 3.4]}
actuators:
  O6: {toward: D, range: [45, 75]}
