name: jansen-leg
description: >-
  One leg of Theo Jansen's Strandbeest, with his published "holy numbers"
  (strandbeest.com; Jansen, "The Great Pretender", 2007): frame a = 38 and
  l = 7.8 between the crank axle O and the pivot B, crank m = 15, bars j = 50
  (A-C), k = 61.9 (A-D), c = 39.3 (B-D), f = 39.4 (E-F), and two rigid
  triangles, b = 41.5, d = 40.1, e = 55.8 (B-C, B-E, C-E) and g = 36.7,
  h = 65.7, i = 49 (D-F, F-foot, D-foot). Pins A, B and D each join three
  links (two pairs each). Lengths read here as cm. Drawn at crank angle
  0 degrees, the foot down.
units: cm
output: leg

links:
  ground: {}         # frame: crank axle O and pivot B
  crank: {}          # m
  bar_j: {}
  bar_k: {}
  triangle_bde: {}   # upper triangle B, C, E
  bar_c: {}
  bar_f: {}
  leg: {}            # lower triangle D, F and the foot

joints:
  O: {links: [ground, crank], at: [0, 0]}
  A: {links: [crank, bar_j, bar_k], at: [15.0, 0.0]}
  B: {links: [ground, triangle_bde, bar_c], at: [-38, -7.8]}
  C: {links: [bar_j, triangle_bde], at: [-24.01353509712779, 31.272097454842687]}
  D: {links: [bar_k, bar_c, leg], at: [-26.952107031572957, -45.51517017008116]}
  E: {links: [triangle_bde, bar_f], at: [-74.79436538093606, 8.143170205896151]}
  F: {links: [bar_f, leg], at: [-59.23151496141499, -28.052930230747734]}

points:
  foot: {link: leg, at: [-43.16011052410475, -91.7569329261232]}

actuators:
  O: {continuous: true}   # the crank turns round and round

hardware:                 # a continuous-rotation servo: the pulse sets its speed
  O: {channel: 0, pin: 9, kind: continuous, stop_us: 1500, max_speed_deg_per_s: 360}

gaits:
  walk:                   # one clockwise turn of the crank per cycle: the foot pushes back (-x) in stance
    period: 2.0
    frames:
      - {O: 0}
      - {O: -90}
      - {O: 180}
      - {O: 90}
    turns: {O: -1}
