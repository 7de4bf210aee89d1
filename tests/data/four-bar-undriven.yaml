name: undriven four-bar
links: {ground: {}, crank: {}, coupler: {}, rocker: {}}
joints:
  A: {links: [ground, crank], at: [0, 0]}
  B: {links: [crank, coupler], at: [0.75, 1.299038105676658]}
  C: {links: [coupler, rocker], at: [4.090800943395862, 3.49882197156106]}
  D: {links: [rocker, ground], at: [4, 0]}
