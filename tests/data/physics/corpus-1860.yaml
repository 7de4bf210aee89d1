# Corpus seed 1860 (assur-465), tests/corpus.py: a triad on three ground pivots (rigid with the ground) and a rigid triangle on the crank, checked near the end of the crank's range.
name: assur-465
links:
  ground: {}
  c1: {}
  T2: {}
  l3: {}
  l4: {}
  l5: {}
  T6: {}
  l7: {}
  l8: {}
  l9: {}
  T10: {}
  l11: {}
  l12: {}
  l13: {}
joints:
  J1:
    links: [ground, c1, l3, l7, l8]
    at: [4.242993, -1.62698]
  J2:
    links: [l3, T2]
    at: [5.456923, -6.372964]
  J3:
    links: [ground, l4]
    at: [0.425256, 1.312971]
  J4:
    links: [l4, T2]
    at: [-5.62525, -2.292122]
  J5:
    links: [ground, l5]
    at: [-1.331187, -2.421646]
  J6:
    links: [l5, T2]
    at: [6.260788, -0.162878]
  J7:
    links: [l7, T6]
    at: [-7.1893, 4.837867]
  J8:
    links: [l8, T6]
    at: [7.693851, -4.213656]
  J9:
    links: [c1, l9]
    at: [-8.954136, 3.423644]
  J10:
    links: [l9, T6]
    at: [4.173532, 1.476365]
  J11:
    links: [l4, l11]
    at: [2.514553, 9.056239]
  J12:
    links: [l11, T10]
    at: [-2.420088, 1.439831]
  J13:
    links: [l5, l12]
    at: [-0.043441, -0.579011]
  J14:
    links: [l12, T10]
    at: [-0.986234, 7.015784]
  J15:
    links: [T6, l13]
    at: [-8.411852, -9.541909]
  J16:
    links: [l13, T10]
    at: [-7.052035, 1.530992]
actuators:
  J1: {toward: J9}
