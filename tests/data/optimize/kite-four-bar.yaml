# A kite four-bar: crank = ground = 2, coupler = rocker = 3. At crank angle 0
# the crank pin B lands on the rocker pivot D: the coupler-rocker dyad's two
# ends coincide and, followed continuously, it comes out in its other mode.
name: kite-four-bar
units: cm
links: {ground: {}, crank: {}, coupler: {}, rocker: {}}
joints:
  A: {links: [ground, crank], at: [0, 0]}
  B: {links: [crank, coupler], at: [0, 2]}
  C: {links: [coupler, rocker], at: [2.8708286933869707, 2.8708286933869707]}
  D: {links: [rocker, ground], at: [2, 0]}
actuators:
  A: {range: [-180, 180]}
