name: slider-crank
links: {ground: {}, crank: {}, rod: {}, slider: {}}
joints:
  A: {links: [ground, crank], at: [0, 0]}
  B: {links: [crank, rod], at: [0, 1]}
  C: {links: [rod, slider], at: [3, 0]}
  D: {type: P, links: [ground, slider], at: [3, 0], axis: [1, 0]}
actuators:
  D: {}
