# The lizard's walk gait: the swing of each servo searched for the distance
# walked per cycle (a heading drift over 1 degree per cycle does not count).
# topo optimize benchmarks/optimize/lizard-gait.yaml --budget 64 --out best.yaml
mechanism: lizard
parameters:
  walk.R1.amplitude: [10, 45]
  walk.R5.amplitude: [10, 45]
  walk.R11.amplitude: [10, 45]
  walk.R12.amplitude: [10, 45]
objective:
  walk_distance: {gait: walk, cycles: 3, max_drift: 1}
constraints:
  servos: {gaits: [walk]}   # the servos' slew_deg_per_s (hardware section) plays it
search:
  popsize: 8
