# Path synthesis with a known answer: place the coupler point P of a
# crank-rocker four-bar so that its curve passes through nine points of the
# curve of the point at (2.6, 4.1) (the four-bar's closed form, crank angles
# -180, -140, ..., 140 degrees; the file draws P at (2.0, 3.4)).
# topo optimize benchmarks/optimize/coupler-path.yaml --budget 800 --plot coupler-path.png
mechanism: ../../tests/data/optimize/coupler-four-bar.yaml
parameters:
  P.x: [1.0, 4.0]
  P.y: [2.5, 5.0]
objective:
  path_error:
    point: P
    targets:
      - [0.04514753044072384, 2.9800011145340757]
      - [-0.3199123249248277, 2.288569823164077]
      - [-0.28577800855050045, 1.8794604058272169]
      - [0.15964363132384218, 2.0054084276197885]
      - [1.181784398707416, 2.8360017953676406]
      - [2.475434837465671, 3.6960717557812752]
      - [2.6, 4.1]
      - [1.7975373885267603, 4.1290946950523875]
      - [0.8008224554686909, 3.6965466815801618]
search:
  popsize: 16
