# Corpus seed 480 (assur-120), tests/corpus.py: a crank carrying a rigid triangle of bars drawn nearly flat (l2, l6, l7): the iterative solver held it only loosely and pushed it through its flat shape.
name: assur-120
links:
  ground: {}
  c1: {}
  l2: {}
  l3: {}
  l4: {}
  l5: {}
  l6: {}
  l7: {}
joints:
  J1:
    links: [ground, c1, l3]
    at: [-4.978384, 3.08053]
  J2:
    links: [c1, l2]
    at: [9.588664, 2.893726]
  J3:
    links: [l2, l3]
    at: [-0.562721, -3.083498]
  J4:
    links: [l2, l4]
    at: [-2.790327, 0.359912]
  J5:
    links: [l4, l5]
    at: [-8.345917, -7.588462]
  J6:
    links: [ground, l5]
    at: [7.486092, -7.227821]
    type: P
    axis: [0.860862, 0.508839]
  J7:
    links: [l2, l6]
    at: [2.527582, -2.041938]
  J8:
    links: [l2, l7]
    at: [-2.585387, -7.693564]
  J9:
    links: [l6, l7]
    at: [8.320658, 3.465429]
