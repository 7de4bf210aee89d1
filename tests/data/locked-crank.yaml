name: locked-crank
description: >-
  A crank pinned to the ground at two points (A and A2): locked, DOF 0, however
  its actuator is set.
links: {ground: {}, crank: {}}
joints:
  A: {links: [ground, crank], at: [0, 0]}
  A2: {links: [ground, crank], at: [0.5, 0]}
points:
  tip: {link: crank, at: [2, 1]}
actuators:
  A: {range: [0, 90], toward: tip}
