name: plate-on-coupler
description: >-
  A four-bar whose coupler holds a plate by one R and one P pair: the plate's
  loop (coupler, plate) is closed by placement alone and the plate cannot move
  on the coupler (the P pair's slide is locked by the pin).
links: {ground: {}, crank: {}, coupler: {}, rocker: {}, plate: {}}
joints:
  A: {links: [ground, crank], at: [0, 0]}
  B: {links: [crank, coupler], at: [1, 2]}
  C: {links: [coupler, rocker], at: [4, 3]}
  D: {links: [rocker, ground], at: [4, 0]}
  E: {links: [coupler, plate], at: [2, 3]}
  S: {links: [coupler, plate], type: P, at: [3, 3.5], axis: [1, 0.2]}
actuators:
  A: {range: [0, 120]}
