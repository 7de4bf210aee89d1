"""A path followed by the Newton solver sample by sample everywhere (the oracle of the fast path).

:func:`solvers.newton.path.follow` takes the batch solution wherever one
Newton step from the sample before lands on it, and continues the path
sample by sample only from where it does not. :func:`follow_each` continues
every sample from the one before (:func:`solvers.newton.path.step`), as the
path solver did before it reused the batch: the two must agree sample for
sample. It has :func:`~solvers.newton.path.follow`'s signature, so a test or
a benchmark can put it in its place.

>>> import numpy as np
>>> from solvers.base import Cycle, LoopProblem, Term
>>> from solvers.newton.equations import System
>>> from solvers.newton.path import follow
>>> p = LoopProblem(("b", "c"), (), (Cycle((Term((0.0, 1.0), angle=0), Term((1.0, 0.0), angle=1)), "c0"),),
...                 reference={"c0": (-1.0, -1.0)})
>>> system = System(p)
>>> line = {"c0.x": -np.linspace(1.0, 1.9, 10), "c0.y": -np.linspace(1.0, 0.0, 10)}
>>> each = follow_each(system, line, system.reference_params(), 10, 1e-12, 2.0, -1)
>>> bool(np.abs(each.x - follow(system, line, system.reference_params(), 10, 1e-12, 2.0, -1).x).max() < 1e-9)
True
"""

from __future__ import annotations

import numpy as np

from solvers.newton.equations import FlatParams, System
from solvers.newton.iteration import independent
from solvers.newton.path import Path, step

__all__ = ["follow_each"]


def follow_each(system: System, p: FlatParams, ref: FlatParams, count: int, tol: float, scale: float,
                mode: int) -> Path:
    """Follow the samples in order, each continued from the one before."""
    batch = independent(system, p, ref, count, tol, scale, mode)
    path = Path(batch.x.copy(), batch.f2.copy(), batch.status.copy(), np.full(count, mode, dtype=np.int8))
    for i in range(1, count):
        step(system, path, batch, i, p, tol, scale, mode)
    return path
