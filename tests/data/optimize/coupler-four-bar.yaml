# The bundled crank-rocker four-bar with a coupler point P to be placed by a
# search (the point's true place is (2.6, 4.1); it is drawn elsewhere here).
name: coupler-four-bar
description: crank-rocker four-bar (ground 4, crank 1.5, coupler 4, rocker 3.5) with a coupler point
units: cm

links:
  ground: {}
  crank: {}
  coupler: {}
  rocker: {}

joints:
  A: {links: [ground, crank], at: [0, 0]}
  B: {links: [crank, coupler], at: [0.75, 1.299038105676658]}
  C: {links: [coupler, rocker], at: [4.090800943395862, 3.49882197156106]}
  D: {links: [rocker, ground], at: [4, 0]}

points:
  P: {link: coupler, at: [2.0, 3.4]}   # the search moves this

actuators:
  A: {range: [-180, 180]}
