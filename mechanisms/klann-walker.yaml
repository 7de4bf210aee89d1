name: klann-walker
description: >-
  A Klann walker seen from the side: four of the bundled Klann legs on one
  crank. Two legs behind the crank shaft at crank phases 180 degrees apart
  and, in front of it, their mirror images (mirrored about the shaft),
  each sharing its partner's crank pin. A Klann foot stands for a little
  more than half a turn, so at every crank angle one foot in front of the
  shaft and one behind it are on the floor. One counter-clockwise turn of
  the crank per cycle walks it toward +x.
units: cm
ground: frame

links:
  frame: {}          # crank shaft and the rocker axles of the four legs
  crank: {}          # one crank, two crank pins

include:             # each leg: the leg's frame is this frame, its crank this crank, its shaft this shaft;
                     # legs on one side share their rocker axles (one pin through both rockers)
  - {file: klann-leg.yaml, prefix: r0., links: {frame: frame, crank: crank}, pins: {shaft: shaft}}
  - {file: klann-leg.yaml, prefix: r1., links: {frame: frame, crank: crank},
     pins: {shaft: shaft, axle_1: r0.axle_1, axle_2: r0.axle_2}, set: {shaft: -90}}
  - {file: klann-leg.yaml, prefix: f0., links: {frame: frame, crank: crank},
     pins: {shaft: shaft, crank_pin: r0.crank_pin}, mirror: x, offset: [35.214, 0]}
  - {file: klann-leg.yaml, prefix: f1., links: {frame: frame, crank: crank},
     pins: {shaft: shaft, crank_pin: r1.crank_pin, axle_1: f0.axle_1, axle_2: f0.axle_2}, mirror: x,
     offset: [35.214, 0], set: {shaft: -90}}

joints:
  shaft: {links: [frame, crank], at: [17.607, 11.807]}

actuators:
  shaft: {continuous: true, toward: r0.crank_pin}

gaits:
  walk:              # one counter-clockwise turn of the crank per cycle
    period: 2.0
    frames:
      - {shaft: 90}
      - {shaft: 180}
      - {shaft: -90}
      - {shaft: 0}
    turns: {shaft: 1}
