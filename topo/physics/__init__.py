"""Physics: pymunk consumers of a kinematic solution.

The simulated mechanism (:mod:`~topo.physics.simulation`), the check of the
kinematics against it (:mod:`~topo.physics.check`) and walking on a floor
(:mod:`~topo.physics.locomotion`). pymunk is imported inside the functions
that need it.
"""
