# Corpus seed 1500 (assur-375), tests/corpus.py: drawn 0.003 from a singularity of loop L3: driven from there, the passive links trailed the slider and were left on another branch.
name: assur-375
links:
  ground: {}
  c1: {}
  T2: {}
  l3: {}
  l4: {}
  l5: {}
  l6: {}
  l7: {}
  l8: {}
  l9: {}
joints:
  J1:
    links: [ground, c1]
    at: [0.032916, -5.277049]
    type: P
    axis: [-0.540292, 0.841477]
  J2:
    links: [c1, l3]
    at: [-3.354749, 9.07554]
  J3:
    links: [l3, T2]
    at: [-8.207546, 7.702654]
  J4:
    links: [ground, l4]
    at: [5.530059, -2.257793]
  J5:
    links: [l4, T2, l7, l8]
    at: [-7.083694, -1.723894]
  J6:
    links: [c1, l5]
    at: [-3.387429, -0.102945]
  J7:
    links: [l5, T2]
    at: [5.732821, -2.212589]
  J8:
    links: [l3, l6]
    at: [9.327918, -9.15969]
  J9:
    links: [l6, l7]
    at: [3.66534, -6.461137]
    type: P
    axis: [0.420904, 0.907105]
  J10:
    links: [l3, l9]
    at: [-4.057837, -1.211714]
  J11:
    links: [l8, l9]
    at: [-5.032634, 5.076356]
