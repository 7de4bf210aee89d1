"""Following a path of samples in order with the Newton solver (spec section 5).

Along a path (``path=True``: samples in order, such as an interpolated gait)
the mechanism moves continuously, so each sample's solution should be the
continuation of the one before, not whatever the reference pose reaches.
Continuing every sample from its predecessor costs a Newton solve per sample,
in Python; :func:`follow` avoids that wherever the batch solution (every
sample reached from the reference pose, all at once, by
:func:`~solvers.newton.iteration.independent`) already is that continuation:
where one Newton step from the sample before lands on it
(:func:`continuous`). Only from the first sample where it does not (a
singularity near, branches meeting) is the path continued sample by sample
(:func:`step`), until it is back on the batch.

At a singularity, the path takes the candidate nearest its previous pose:
the continuation across it (another assembly mode, recorded per sample in
``modes``) or the batch solution in the drawn mode.

Examples
--------
Two unit bars reaching along a line within their reach: a path along the line
stays in the drawn mode (its determinant's sign, -1) at every sample.

>>> from solvers.base import Cycle, LoopProblem, Term
>>> from solvers.newton.equations import System
>>> p = LoopProblem(("b", "c"), (), (Cycle((Term((0.0, 1.0), angle=0), Term((1.0, 0.0), angle=1)), "c0"),),
...                 reference={"c0": (-1.0, -1.0)})
>>> system = System(p)
>>> line = {"c0.x": -np.linspace(1.0, 1.9, 10), "c0.y": -np.linspace(1.0, 0.0, 10)}
>>> found = follow(system, line, system.reference_params(), 10, 1e-12, 2.0, -1)
>>> found.status.tolist() == [0] * 10, found.modes.tolist() == [-1] * 10
(True, True)
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ..base import BoolArray, FloatArray, Status, StatusArray
from .equations import FlatParams, System, take
from .iteration import Samples, classify, continuation, distance, independent, sign

__all__ = ["Path", "continuous", "step", "follow"]


class Path(NamedTuple):
    """Solutions along a path: :class:`~solvers.newton.iteration.Samples` and the mode (S,) of each."""

    x: FloatArray
    f2: FloatArray
    status: StatusArray
    modes: StatusArray


def continuous(system: System, x: FloatArray, status: StatusArray, p: FlatParams, scale: float) -> BoolArray:
    """(S - 1,) True where solution ``i`` is where a Newton step from solution ``i - 1`` lands.

    Both must be closed in the drawn mode; a step from ``x[i - 1]`` with
    the parameters of sample ``i`` must land within a tenth of the distance
    between them (Newton contracts toward that root: following the path
    from ``i - 1`` finds it).
    """
    ok: BoolArray = (status[1:] == Status.CLOSED) & (status[:-1] == Status.CLOSED)
    index = np.flatnonzero(ok) + 1
    if index.size == 0:
        return ok
    start = x[index - 1]
    f, jac = system(start, take(p, index))
    landed = start - (np.linalg.pinv(jac) @ f[:, :, None])[:, :, 0]
    miss = distance(system, landed, x[index])
    span = distance(system, x[index], start)
    ok[index - 1] = miss <= 0.1 * span + 1e-9 * (1.0 + scale)
    return ok


def step(system: System, path: Path, batch: Samples, i: int, p: FlatParams, tol: float, scale: float,
         mode: int) -> None:
    """Continue the path from sample ``i - 1`` to ``i`` (the arrays of ``path`` updated in place).

    A continuation that stays in the current mode is taken as before
    (one step, else 4 or 16 sub-steps). Where none does, the path passes
    a singularity: the candidates are the continuation across it and the
    batch solution in the drawn mode, and the path takes the one nearest
    its previous pose. After a sample that did not close it restarts
    from the batch (the drawn mode).
    """
    x, f2, status, modes = path
    bx, bf2, bstatus = batch
    pi = take(p, slice(i, i + 1))
    current = int(modes[i - 1])
    if status[i - 1] != Status.CLOSED:
        x[i], f2[i], status[i], modes[i] = bx[i], bf2[i], bstatus[i], mode
        return
    px, pp = x[i - 1:i].copy(), take(p, slice(i - 1, i))
    trial = px
    for steps in (1, 4, 16):
        trial = px.copy()
        tf2, flipped = continuation(system, trial, pp, pi, tol, scale, steps, current, final=30)
        ts = classify(system, trial, pi, tf2, tol, current)
        if ts[0] == Status.CLOSED and not flipped[0]:
            x[i], f2[i], status[i], modes[i] = trial[0], tf2[0], ts[0], current
            return
    candidates: list[tuple[FloatArray, float, int]] = []
    if tf2[0] <= tol * tol:   # the continuation across the singularity closed
        turned = int(sign(system, trial, pi)[0]) if mode else 0
        candidates.append((trial[0], float(tf2[0]), turned or current))
    if bstatus[i] == Status.CLOSED:
        candidates.append((bx[i], float(bf2[i]), mode))
    if not candidates:
        x[i], f2[i], status[i], modes[i] = bx[i], bf2[i], bstatus[i], mode
        return
    near = min(candidates, key=lambda c: float(distance(system, c[0][None], px)[0]))
    x[i], f2[i], status[i], modes[i] = near[0], near[1], Status.CLOSED, near[2]


def follow(system: System, p: FlatParams, ref: FlatParams, count: int, tol: float, scale: float,
           mode: int) -> Path:
    """Follow the samples in order, reusing the batch wherever it is continuous.

    The batch (every sample from the reference pose) is taken wherever a
    Newton step from the sample before lands on it (so continuing the
    path from there would find the same root, in the same mode); the
    path is continued sample by sample (:func:`step`) from the first
    sample where that fails until it is back on the batch solution.
    """
    batch = independent(system, p, ref, count, tol, scale, mode)
    path = Path(batch.x.copy(), batch.f2.copy(), batch.status.copy(), np.full(count, mode, dtype=np.int8))
    if count < 2:
        return path
    smooth = continuous(system, batch.x, batch.status, p, scale)
    events = np.flatnonzero(~smooth) + 1
    i, on_batch, k = 1, True, 0
    while i < count:
        if on_batch:
            while k < events.size and events[k] < i:
                k += 1
            if k == events.size:
                break
            i = int(events[k])
        step(system, path, batch, i, p, tol, scale, mode)
        on_batch = bool(path.modes[i] == mode and path.status[i] == batch.status[i]
                        and distance(system, path.x[i:i + 1], batch.x[i:i + 1])[0] <= 1e-7 * (1.0 + scale))
        i += 1
    return path
