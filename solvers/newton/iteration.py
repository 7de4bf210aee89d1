"""Levenberg-Marquardt iteration, continuation from the reference pose, and reseeding.

The iteration (:func:`levenberg_marquardt`) is Newton's with a damping that
vanishes as it converges: near a root it keeps Newton's quadratic
convergence, and where the loop cannot close it settles on the least-squares
minimum of the closure residual (that residual is the gap). It refines many
samples at once, each with its own damping, and drops those that converged.

An independent sample is reached by **continuation** (:func:`continuation`):
the known quantities move from their reference values to the sample's in a
few steps, Newton following, so the solution stays on the circuit of the
drawing. Where continuation does not close (an unreachable stretch on the way,
a fold of the reference circuit) the samples are **reseeded**
(:func:`restart`): several starting points at once, keeping a solution in the
reference assembly mode, or reporting ``OTHER_BRANCH`` when only others are
found. :func:`independent` does both for every sample.

Examples
--------
Two unit bars from the origin reaching (1.5, 0), from the drawn pose reaching (1, 1) (in the
mode of the drawing: its Jacobian's determinant is negative):

>>> from solvers.base import Cycle, LoopProblem, Term
>>> from solvers.newton.equations import System
>>> p = LoopProblem(("b", "c"), (), (Cycle((Term((0.0, 1.0), angle=0), Term((1.0, 0.0), angle=1)), "c0"),),
...                 reference={"c0": (-1.0, -1.0)})
>>> system = System(p)
>>> found = independent(system, {"c0.x": np.array([-1.5]), "c0.y": np.array([0.0])},
...                     system.reference_params(), 1, 1e-12, 2.0, -1)
>>> found.status.tolist(), round(float(np.cos(found.x[0, 0])), 9)
([0], 0.661437828)
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from ..base import BoolArray, FloatArray, Status, StatusArray
from .equations import FlatParams, System, take

__all__ = ["CLOSURE_TOLERANCE", "CONTINUATION_STEPS", "RESTARTS", "Samples", "levenberg_marquardt", "blend",
           "distance", "sign", "classify", "continuation", "independent", "restart"]

#: Residual (times the mechanism's size) below which a loop counts as closed.
CLOSURE_TOLERANCE = 1e-12
#: Continuation steps from the reference pose to an independent sample.
CONTINUATION_STEPS = 8
#: Extra random starting points tried when continuation does not reach a sample.
RESTARTS = 12


class Samples(NamedTuple):
    """Solutions of S samples: unknowns ``x`` (S, n), squared residuals ``f2`` (S,), ``status`` (S,)."""

    x: FloatArray
    f2: FloatArray
    status: StatusArray


def blend(start: FlatParams, end: FlatParams, t: float, directions: Iterable[str] = ()) -> dict[str, FloatArray]:
    """Parameters a fraction ``t`` of the way from ``start`` to ``end``."""
    out = {k: (1.0 - t) * start[k] + t * end[k] for k in end}
    for base in directions:  # known slide directions stay unit vectors along the way
        norm = np.hypot(out[base + ".x"], out[base + ".y"])
        norm = np.where(norm > 0, norm, 1.0)
        out[base + ".x"] = out[base + ".x"] / norm
        out[base + ".y"] = out[base + ".y"] / norm
    return out


def levenberg_marquardt(system: System, x: FloatArray, p: FlatParams, tol: float, scale: float,
                        iterations: int = 60) -> FloatArray:
    """Refine ``x`` (S, n) in place; return the squared residual norms (S,)."""
    f, jac = system(x, p)
    f2: FloatArray = np.einsum("sm,sm->s", f, f)
    damping = np.full(x.shape[0], 1e-4)
    active = f2 > tol * tol
    floor = (1e-12 * scale) ** 2
    eye = np.eye(system.n)
    for _ in range(iterations):
        index = np.flatnonzero(active)
        if index.size == 0:
            break
        ja, fa = jac[index], f[index]
        jt = ja.transpose(0, 2, 1)
        normal = jt @ ja
        grad = np.einsum("smn,sm->sn", ja, fa)
        diag = np.einsum("snn->sn", normal) + floor
        lhs = normal + damping[index, None, None] * diag[:, :, None] * eye
        step = np.linalg.solve(lhs, -grad[:, :, None])[:, :, 0]
        trial = x[index] + step
        ft, jt_new = system(trial, take(p, index))
        f2t = np.einsum("sm,sm->s", ft, ft)
        better = f2t < f2[index]
        good = index[better]
        x[good], f[good], jac[good], f2[good] = trial[better], ft[better], jt_new[better], f2t[better]
        damping[good] = np.maximum(damping[good] * 0.1, 1e-15)
        damping[index[~better]] *= 10.0
        tiny = np.max(np.abs(step), axis=1) <= 1e-15 * (1.0 + np.max(np.abs(x[index]), axis=1))
        active[index] = (f2[index] > tol * tol) & (damping[index] < 1e12) & ~(tiny & ~better)
    return f2


def distance(system: System, x: FloatArray, y: FloatArray) -> FloatArray:
    """Largest difference of unknowns (S,), rotations compared modulo a full turn."""
    d = x - y
    d[:, :system.angles] = (d[:, :system.angles] + np.pi) % (2 * np.pi) - np.pi
    largest: FloatArray = np.max(np.abs(d), axis=1) if d.shape[1] else np.zeros(d.shape[0])
    return largest


def sign(system: System, x: FloatArray, p: FlatParams) -> NDArray[np.int_]:
    """The sign of the Jacobian's determinant at each sample (0 for every sample when not square)."""
    if not system.square or x.shape[0] == 0:
        return np.zeros(x.shape[0], dtype=int)
    _, jac = system(x, p)
    det: FloatArray = np.linalg.det(jac)
    return np.sign(det).astype(int)


def classify(system: System, x: FloatArray, p: FlatParams, f2: FloatArray, tol: float, mode: int) -> StatusArray:
    """CLOSED, UNREACHABLE, or OTHER_BRANCH where closed with a determinant of the other sign than ``mode``."""
    status = np.where(f2 <= tol * tol, Status.CLOSED, Status.UNREACHABLE).astype(np.int8)
    if mode:
        closed = status == Status.CLOSED
        wrong = np.zeros_like(closed)
        wrong[closed] = sign(system, x[closed], take(p, closed)) != mode
        status[wrong] = Status.OTHER_BRANCH
    return status


def continuation(system: System, x: FloatArray, start: FlatParams, end: FlatParams, tol: float, scale: float,
                 steps: int, mode: int, final: int = 60) -> tuple[FloatArray, BoolArray]:
    """Move from parameters ``start`` to ``end`` in ``steps``; ``x`` is updated in place.

    Returns the squared residuals at ``end`` and where the determinant took
    the sign opposite to ``mode`` on the way (a singularity crossed).
    """
    flipped = np.zeros(x.shape[0], dtype=bool)
    for k in range(1, steps + 1):
        pk = blend(start, end, k / steps, system.directions) if k < steps else end
        f2 = levenberg_marquardt(system, x, pk, tol if k == steps else tol * 1e3, scale,
                                 iterations=final if k == steps else 12)
        if mode:
            flipped |= sign(system, x, pk) == -mode
    return f2, flipped


def independent(system: System, p: FlatParams, ref: FlatParams, count: int, tol: float, scale: float,
                mode: int) -> Samples:
    """Every sample by continuation from the reference pose, reseeded where that does not close."""
    x = np.zeros((count, system.n))
    start = {k: np.broadcast_to(v, (count,)) for k, v in ref.items()}
    f2, _ = continuation(system, x, start, p, tol, scale, CONTINUATION_STEPS, mode)
    status = classify(system, x, p, f2, tol, mode)
    retry = np.flatnonzero(status != Status.CLOSED)
    if retry.size:
        restart(system, x, f2, status, retry, p, tol, scale, mode)
    return Samples(x, f2, status)


def restart(system: System, x: FloatArray, f2: FloatArray, status: StatusArray, index: np.ndarray, p: FlatParams,
            tol: float, scale: float, mode: int) -> None:
    """Several starting points for samples ``index`` at once; keep the reference mode if found.

    ``x``, ``f2`` and ``status`` are updated in place where a start does better.
    """
    rng = np.random.default_rng(20240)
    count, n = index.size, system.n
    spread = np.array([np.pi] * system.angles + [scale] * (n - system.angles))
    starts = [np.zeros((count, n))] + [rng.uniform(-1.0, 1.0, (count, n)) * spread for _ in range(RESTARTS)]
    trial = np.concatenate(starts)
    sub = take(p, np.tile(index, len(starts)))
    tf2 = levenberg_marquardt(system, trial, sub, tol, scale, iterations=40)
    ts = classify(system, trial, sub, tf2, tol, mode)
    # a solution found from a fresh start is the reference mode only if every orientation sign
    # of the reference pose agrees as well (the determinant's sign alone is shared by several)
    wanted = system.orientation(np.zeros((1, n)), system.reference_params())[0]
    signs = system.orientation(trial, sub)
    differs = np.any((signs != wanted) & (wanted != 0) & (signs != 0), axis=1)
    ts[(ts == Status.CLOSED) & differs] = Status.OTHER_BRANCH
    # rank: reference mode, then another mode, then the smallest residual; the current
    # (continuation) result competes as a candidate too
    rank = np.where(ts == Status.CLOSED, 0, np.where(ts == Status.OTHER_BRANCH, 1, 2)).reshape(len(starts), count)
    residual = tf2.reshape(len(starts), count)
    order = np.lexsort((residual, rank), axis=0)[0]
    pick = order * count + np.arange(count)
    current = np.where(status[index] == Status.CLOSED, 0, np.where(status[index] == Status.OTHER_BRANCH, 1, 2))
    better = (rank[order, np.arange(count)] < current) | (
        (rank[order, np.arange(count)] == current) & (current == 2)
        & (residual[order, np.arange(count)] < f2[index]))
    chosen = index[better]
    x[chosen], f2[chosen], status[chosen] = trial[pick[better]], tf2[pick[better]], ts[pick[better]]
