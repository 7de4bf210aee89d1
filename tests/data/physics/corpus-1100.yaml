# Corpus seed 1100 (assur-275), tests/corpus.py: two links pinned together twice (one rigid body) and a triad: the pose reached along the route is not the one solved alone.
name: assur-275
links:
  ground: {}
  c1: {}
  l2: {}
  l3: {}
  T4: {}
  l5: {}
  l6: {}
  l7: {}
  l8: {}
  l9: {}
joints:
  J1:
    links: [ground, c1]
    at: [-9.386888, -9.16673]
    type: P
    axis: [-0.937013, 0.349295]
  J2:
    links: [ground, l2, l3]
    at: [-3.546237, -3.275909]
  J3:
    links: [l2, l3]
    at: [4.206242, 2.677627]
  J4:
    links: [ground, l5]
    at: [-2.271119, -9.31799]
  J5:
    links: [l5, T4]
    at: [5.013667, 3.675654]
  J6:
    links: [l2, l6]
    at: [-8.284763, -9.102642]
  J7:
    links: [l6, T4]
    at: [2.499573, -1.056713]
  J8:
    links: [l2, l7]
    at: [8.445907, 0.566771]
  J9:
    links: [l7, T4]
    at: [4.098169, -9.906225]
  J10:
    links: [l7, l8]
    at: [-9.56092, 6.96478]
  J11:
    links: [l2, l9]
    at: [-3.772995, 3.609537]
  J12:
    links: [l8, l9]
    at: [8.583728, -2.962024]
