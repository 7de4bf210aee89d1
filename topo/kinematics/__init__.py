"""Kinematics: where everything is.

Actuator values (:mod:`~topo.kinematics.actuation`), the assembly plan and
its solutions (:mod:`~topo.kinematics.assembly`), gaits
(:mod:`~topo.kinematics.gaits`), vector-loop equations
(:mod:`~topo.kinematics.equations`) and workspace sweeps
(:mod:`~topo.kinematics.workspace`). Nothing here imports
:mod:`topo.structure`.
"""
