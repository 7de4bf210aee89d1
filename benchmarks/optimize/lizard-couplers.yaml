# The lizard's body couplers (the links that carry its feet): their lengths
# searched for the distance walked per cycle by its walk gait, the gait kept
# as written. Each foot keeps its place near its coupler's first joint.
# topo optimize benchmarks/optimize/lizard-couplers.yaml --budget 96 --out best.yaml
mechanism: lizard
parameters:
  e.length: [3.5, 5.5]      # left body coupler, front (R7-R8)
  f.length: [3.5, 5.5]      # left body coupler, rear (R8-R10)
  h.length: [3.5, 5.5]      # right body coupler, front (R6-R9)
  i.length: [3.5, 5.5]      # right body coupler, rear (R9-R13)
objective:
  walk_distance: {gait: walk, cycles: 3, max_drift: 1}
constraints:
  gaits: [walk]             # every pose of the gait assembles
search:
  popsize: 8
