"""Reference implementations the tests hold the product against.

Each is a slower or more direct way to the same result as a product code
path, kept here rather than in the product because only the tests take it:

* :mod:`oracles.sympy_equations`: the residual and Jacobian of a loop
  problem derived with sympy, against the written-out
  :func:`solvers.newton.loop_equations`;
* :mod:`oracles.newton_path`: a path continued sample by sample everywhere,
  against :func:`solvers.newton.path.follow`, which reuses the batch wherever
  it is continuous.
"""
