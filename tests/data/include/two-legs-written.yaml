name: two-legs
description: two four-bar legs on one crank, the second the mirror image of the first
units: cm
ground: body
links:
  body: {}
  crank: {}
  l.coupler: {}
  l.rocker: {}
  r.coupler: {}
  r.rocker: {}
joints:
  O: {links: [body, crank], at: [0, 0]}
  l.B: {links: [crank, l.coupler, r.coupler], at: [0, 1]}
  l.C: {links: [l.coupler, l.rocker], at: [3, 3.5]}
  l.D: {links: [l.rocker, body], at: [4, 0]}
  r.C: {links: [r.coupler, r.rocker], at: [-3, 3.5]}
  r.D: {links: [r.rocker, body], at: [-4, 0]}
points:
  l.foot: {link: l.coupler, at: [2, -2]}
  r.foot: {link: r.coupler, at: [-2, -2]}
actuators:
  O: {continuous: true}
