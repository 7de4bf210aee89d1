name: pushed-rocker
units: cm
links: {ground: {}, slider: {}, coupler: {}, rocker: {}}
joints:
  S: {type: P, links: [ground, slider], at: [0, 0], axis: [1, 0]}
  B: {links: [slider, coupler], at: [0, 0]}
  C: {links: [coupler, rocker], at: [2, 2]}
  D: {links: [rocker, ground], at: [4, 0]}
points:
  tip: {link: coupler, at: [1, 1.5]}
actuators:
  S: {range: [-1, 1]}
