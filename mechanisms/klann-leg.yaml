name: klann-leg
description: >-
  Joe Klann's walking leg: the example leg of US patent 6,260,862 ("Walking
  device", 2001), with the link lengths implied by the patent's table of
  example coordinates (as reproduced in the Wikipedia article "Klann
  linkage"): crank shaft 15 at (17.607, 11.807), rocker axles 9 at
  (17.818, 16.076) and 11 at (12.101, 10.186), crank 29 at (14.631, 11.807),
  elbow 27 at (9.125, 11.807), knee 35 at (3.024, 13.099), hip 37 at
  (11.119, 19.200), foot 33 at (0, 0); read here as cm. A Stephenson six-bar:
  frame, crank, ternary connecting rod (crank pin, elbow, knee), two grounded
  rockers and the ternary leg (knee, hip, foot). The patent's pose has the
  crank at 180 degrees, in line with the rod's crank-elbow side; this file
  keeps the patent's assembly mode but is drawn at crank angle 90
  degrees, away from that line.
units: cm
ground: frame
output: leg

links:
  frame: {}            # crank shaft 15, rocker axles 9 and 11
  crank: {}            # 13
  connecting_rod: {}   # 21: crank pin 29, elbow 27, knee 35
  rocker_1: {}         # first rocker arm 5: axle 9 to hip 37
  rocker_2: {}         # second rocker arm 7: axle 11 to elbow 27
  leg: {}              # 31: knee 35, hip 37, foot 33

joints:
  shaft: {links: [frame, crank], at: [17.607, 11.807]}
  crank_pin: {links: [crank, connecting_rod], at: [17.607, 14.783]}
  elbow: {links: [connecting_rod, rocker_2], at: [12.23579050868032, 13.57215541857867]}
  axle_2: {links: [frame, rocker_2], at: [12.101, 10.186]}
  knee: {links: [connecting_rod, leg], at: [6.000018567936094, 13.490833201276358]}
  hip: {links: [leg, rocker_1], at: [12.531789730596731, 21.2424260362126]}
  axle_1: {links: [frame, rocker_1], at: [17.818, 16.076]}

points:
  foot: {link: leg, at: [5.971269613563737, 0.04733847343038278]}

actuators:
  shaft: {continuous: true}   # the crank turns round and round

gaits:
  walk:                       # one counter-clockwise turn per cycle: the foot pushes back (-x) in stance
    period: 2.0
    frames:
      - {shaft: 90}
      - {shaft: 180}
      - {shaft: -90}
      - {shaft: 0}
    turns: {shaft: 1}
