name: redundant-bearing
description: >-
  A four-bar whose crank turns in two coaxial bearings on the ground (A and A2,
  drawn at one point, as two R pairs between the same two links): DOF 1 with
  a redundant pair.
links: {ground: {}, crank: {}, coupler: {}, rocker: {}}
joints:
  A: {links: [ground, crank], at: [0, 0]}
  A2: {links: [ground, crank], at: [0, 0]}
  B: {links: [crank, coupler], at: [1, 2]}
  C: {links: [coupler, rocker], at: [4, 3]}
  D: {links: [rocker, ground], at: [4, 0]}
actuators:
  A: {range: [0, 120], toward: B}
