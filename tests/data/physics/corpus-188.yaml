# Corpus seed 188 (assur-47), tests/corpus.py: a triad 0.02 from singular everywhere: at 50 solver iterations a step never closed it.
name: assur-47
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
    at: [-0.696389, -7.925499]
    type: P
    axis: [-0.994583, 0.10395]
  J2:
    links: [ground, l3]
    at: [5.009292, 5.859564]
  J3:
    links: [l3, T2]
    at: [1.076578, 6.434765]
  J4:
    links: [ground, l4]
    at: [-1.32621, -3.793405]
  J5:
    links: [l4, T2]
    at: [4.288535, 8.043494]
  J6:
    links: [c1, l5]
    at: [2.203935, -8.769994]
  J7:
    links: [l5, T2]
    at: [1.021368, -7.751345]
  J8:
    links: [l3, l6]
    at: [8.902374, 4.413924]
  J9:
    links: [l5, l7]
    at: [3.941055, 0.978303]
  J10:
    links: [l6, l7]
    at: [-4.178369, -1.498127]
  J11:
    links: [l7, l8]
    at: [3.371194, -0.942504]
  J12:
    links: [l6, l9]
    at: [7.297316, 8.840108]
  J13:
    links: [l8, l9]
    at: [9.327706, -9.684889]
actuators:
  J1:
    range: [-3, 3]
