name: two-legs
description: two four-bar legs on one crank, the second the mirror image of the first
units: cm
ground: body
links: {body: {}, crank: {}}
include:
  - {file: leg.yaml, prefix: l., links: {ground: body, crank: crank}, pins: {A: O}}
  - {file: leg.yaml, prefix: r., links: {ground: body, crank: crank}, pins: {A: O, B: l.B}, mirror: x}
joints:
  O: {links: [body, crank], at: [0, 0]}
actuators:
  O: {continuous: true}
