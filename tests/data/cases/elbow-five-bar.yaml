name: elbow-five-bar
units: cm
links: {ground: {}, crank_a: {}, coupler_a: {}, coupler_b: {}, crank_b: {}}
joints:
  A: {links: [ground, crank_a], at: [0, 0]}
  B: {links: [crank_a, coupler_a], at: [-0.6840402866513373, 1.8793852415718169]}
  C: {links: [coupler_a, coupler_b], at: [2.0, 3.2195075268997657]}
  D: {links: [coupler_b, crank_b], at: [4.684040286651338, 1.8793852415718166]}
  E: {links: [ground, crank_b], at: [4, 0]}
actuators:
  A: {range: [80, 140]}
  B: {toward: C, from: A, range: [90, 200]}
