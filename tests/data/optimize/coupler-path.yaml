# Path synthesis with a known answer: the targets lie on the curve of the
# coupler point at (2.6, 4.1) (computed in the tests with the four-bar's
# closed form, not topo's solver).
mechanism: coupler-four-bar.yaml
parameters:
  P.x: [1.0, 4.0]
  P.y: [2.5, 5.0]
objective:
  path_error:
    point: P
    targets: [[2.6, 4.1]]       # replaced by the tests
search:
  popsize: 16
