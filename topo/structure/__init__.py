"""Structure: what moves, before anything is solved.

Degrees of freedom three ways (:mod:`~topo.structure.dof`), Yang's POC sets
(:mod:`~topo.structure.pocsets`, the analysis in :mod:`~topo.structure.poc`
on the branches of :mod:`~topo.structure.branches`), the Jacobian mobility at assembled poses
(:mod:`~topo.structure.mobility`, its Jacobian factored loop by loop in
:mod:`~topo.structure.factor`), the choice and check of driving pairs
(:mod:`~topo.structure.driving`) and the coupling degree
(:mod:`~topo.structure.coupling`). Nothing here imports
:mod:`topo.kinematics`.
"""
