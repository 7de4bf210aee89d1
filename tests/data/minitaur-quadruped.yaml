name: minitaur-quadruped
description: >-
  A Minitaur/Doggo-style quadruped: four symmetric five-bar legs, each hip one
  pin through the body and both upper links (coaxial motors).
ground: body
links:
  body: {}
  upper_l0: {}
  lower_l0: {}
  upper_r0: {}
  lower_r0: {}
  upper_l1: {}
  lower_l1: {}
  upper_r1: {}
  lower_r1: {}
  upper_l2: {}
  lower_l2: {}
  upper_r2: {}
  lower_r2: {}
  upper_l3: {}
  lower_l3: {}
  upper_r3: {}
  lower_r3: {}
joints:
  H0: {links: [body, upper_l0, upper_r0], at: [0, 0]}
  KL0: {links: [upper_l0, lower_l0], at: [5.000000000, -8.660254038]}
  KR0: {links: [upper_r0, lower_r0], at: [-5.000000000, -8.660254038]}
  F0: {links: [lower_l0, lower_r0], at: [0, -28.025170769]}
  H1: {links: [body, upper_l1, upper_r1], at: [0, 30]}
  KL1: {links: [upper_l1, lower_l1], at: [5.000000000, 21.339745962]}
  KR1: {links: [upper_r1, lower_r1], at: [-5.000000000, 21.339745962]}
  F1: {links: [lower_l1, lower_r1], at: [0, 1.974829231]}
  H2: {links: [body, upper_l2, upper_r2], at: [60, 0]}
  KL2: {links: [upper_l2, lower_l2], at: [65.000000000, -8.660254038]}
  KR2: {links: [upper_r2, lower_r2], at: [55.000000000, -8.660254038]}
  F2: {links: [lower_l2, lower_r2], at: [60, -28.025170769]}
  H3: {links: [body, upper_l3, upper_r3], at: [60, 30]}
  KL3: {links: [upper_l3, lower_l3], at: [65.000000000, 21.339745962]}
  KR3: {links: [upper_r3, lower_r3], at: [55.000000000, 21.339745962]}
  F3: {links: [lower_l3, lower_r3], at: [60, 1.974829231]}
actuators:
  H0: {range: [-120, 0]}
  H0#2: {range: [-180, -60]}
  H1: {range: [-120, 0]}
  H1#2: {range: [-180, -60]}
  H2: {range: [-120, 0]}
  H2#2: {range: [-180, -60]}
  H3: {range: [-120, 0]}
  H3#2: {range: [-180, -60]}
