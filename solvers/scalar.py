"""The scalar forms of the closed-form solvers: one pose on Python floats.

Each closed form of :mod:`solvers.dyad` has a scalar twin (reached through
:meth:`DyadRRR.scalar <solvers.dyad.DyadRRR.scalar>` and the others): the
same arithmetic on floats, its constants (segments, lengths, assembly mode,
tolerance) taken from the problem once, so that a single pose costs a few
float operations instead of numpy's per-call overhead on 0-d arrays. A
scalar closure maps the problem's parameters (floats) to a
:data:`ScalarResult`, the fields of a :class:`~solvers.base.BlockResult` as
floats.

Examples
--------
Two unit bars from the origin (drawn along +y and +x) reaching (1, 1):
both keep their drawn direction, and the dyad could stretch or fold by
2 - √2 before it meets a singularity.

>>> solve = rrr((0.0, 1.0), (1.0, 0.0), sigma=1, tol=1e-12, offset="c0")
>>> rotations, slides, status, gap, margin = solve({"c0": (-1.0, -1.0)})
>>> [round(v, 12) for pair in rotations for v in pair], status, round(margin, 12)
([1.0, 0.0, 1.0, 0.0], 0, 0.585786437627)
"""

from __future__ import annotations

import math
import operator
from collections.abc import Callable

import numpy as np

from .base import Params, Status, Vector

__all__ = ["ScalarResult", "ScalarSolve", "rrr", "rrp", "rpr", "rigid_turn", "rigid_slide"]

#: One pose's closure: ``(rotations, slides, status, gap, margin)``, the fields of a
#: :class:`~solvers.base.BlockResult` as floats (``rotations`` as ``(cos, sin)`` pairs).
ScalarResult = tuple[tuple[tuple[float, float], ...], tuple[float, ...], int, float, float]

#: A scalar closure: the problem's parameters (floats) to its :data:`ScalarResult`.
ScalarSolve = Callable[[Params], ScalarResult]

_CLOSED, _UNREACHABLE, _INDETERMINATE = int(Status.CLOSED), int(Status.UNREACHABLE), int(Status.INDETERMINATE)
_NO_TURN = (1.0, 0.0)


def _offset(key: str | None) -> Callable[[Params], tuple[float, float]]:
    """The known offset of the only cycle (named ``key``), from float parameters."""
    if key is None:
        return lambda params: (0.0, 0.0)
    return operator.itemgetter(key)


def _rotation(v: Vector, wx: float, wy: float, scale2: float) -> tuple[float, float]:
    """:func:`solvers.onecycle.rotation_onto` of one closed pose."""
    return (v[0] * wx + v[1] * wy) / scale2, (v[0] * wy - v[1] * wx) / scale2


def _finish(status: int, gap: float, margin: float) -> tuple[int, float, float]:
    """The gap and margin of :func:`solvers.onecycle.finish` for one pose."""
    if status == _CLOSED:
        return status, 0.0, max(margin, 0.0)
    return status, max(gap, 0.0), 0.0


def rrr(v1: Vector, v2: Vector, sigma: int, tol: float, offset: str | None) -> ScalarSolve:
    """The RRR dyad (circle-circle) with segments ``v1``, ``v2`` in assembly mode ``sigma``."""
    l1, l2 = float(np.hypot(*v1)), float(np.hypot(*v2))
    total, diff = l1 + l2, abs(l1 - l2)
    squares, s1, s2 = l1 * l1 - l2 * l2, l1 * l1, l2 * l2
    known = _offset(offset)
    sqrt = math.sqrt

    def solve(params: Params) -> ScalarResult:
        cx, cy = known(params)
        dx, dy = -cx, -cy
        d2 = dx * dx + dy * dy
        d = sqrt(d2)
        outer, inner = total - d, d - diff
        margin = min(outer, inner)
        if d <= tol and diff <= tol:
            return (_NO_TURN, _NO_TURN), (), _INDETERMINATE, 0.0, 0.0
        if margin < -tol:
            return (_NO_TURN, _NO_TURN), (), _UNREACHABLE, max(-margin, 0.0), 0.0
        area16 = max(outer, 0.0) * (total + d) * max(inner, 0.0) * (d + diff)
        safe = d2 if d2 > 0.0 else 1.0
        along = (d2 + squares) / (2.0 * safe)
        across = sigma * sqrt(area16) / (2.0 * safe)
        w1x, w1y = along * dx - across * dy, along * dy + across * dx
        r1 = _rotation(v1, w1x, w1y, s1)
        r2 = _rotation(v2, dx - w1x, dy - w1y, s2)
        return (r1, r2), (), _CLOSED, 0.0, max(margin, 0.0)
    return solve


def rrp(v: Vector, sigma: int, tol: float, offset: str | None, direction: str, sign: int) -> ScalarSolve:
    """The RRP dyad (circle-line): segment ``v``, a slide along the known unit ``sign * direction``."""
    length = float(np.hypot(*v))
    known = _offset(offset)

    def solve(params: Params) -> ScalarResult:
        cx, cy = known(params)
        ux, uy = params[direction]
        wx, wy = sign * ux, sign * uy
        along = cx * wx + cy * wy
        off_line = abs(cx * wy - cy * wx)
        margin = length - off_line
        if margin < -tol:
            return (_NO_TURN,), (0.0,), *_finish(_UNREACHABLE, -margin, margin)
        root = math.sqrt(max(margin, 0.0) * (length + off_line))
        s = -along + sigma * root
        rot = _rotation(v, -cx - s * wx, -cy - s * wy, length * length)
        return (rot,), (s,), *_finish(_CLOSED, -margin, margin)
    return solve


def rpr(v: Vector, u: Vector, along: float, off_line: float, sigma: int, tol: float,
        offset: str | None) -> ScalarSolve:
    """The RPR dyad: the link turns ``v + s u`` (``along = v.u``, ``off_line = |v x u|``)."""
    known = _offset(offset)

    def solve(params: Params) -> ScalarResult:
        cx, cy = known(params)
        d = math.sqrt(cx * cx + cy * cy)
        margin = d - off_line
        if d <= tol and off_line <= tol:
            return (_NO_TURN,), (0.0,), *_finish(_INDETERMINATE, 0.0, margin)
        if margin < -tol:
            return (_NO_TURN,), (0.0,), *_finish(_UNREACHABLE, -margin, margin)
        root = math.sqrt(max(margin, 0.0) * (d + off_line))
        s = -along + sigma * root
        ex, ey = v[0] + s * u[0], v[1] + s * u[1]
        safe = d * d
        rot = (-(ex * cx + ey * cy) / safe, -(ex * cy - ey * cx) / safe)
        return (rot,), (s,), *_finish(_CLOSED, 0.0, margin)
    return solve


def rigid_turn(v: Vector, tol: float, offset: str | None) -> ScalarSolve:
    """A rigid closure by one rotation: segment ``v`` between two placed pins."""
    length = float(np.hypot(*v))
    known = _offset(offset)

    def turn(params: Params) -> ScalarResult:
        cx, cy = known(params)
        d = math.sqrt(cx * cx + cy * cy)
        gap = abs(d - length)
        if gap <= tol and d > 0:
            rot = _rotation(v, -cx, -cy, length * d)
            return (rot,), (), *_finish(_CLOSED, gap, tol - gap)
        return (_NO_TURN,), (), *_finish(_UNREACHABLE, gap, tol - gap)
    return turn


def rigid_slide(tol: float, offset: str | None, direction: str, sign: int) -> ScalarSolve:
    """A rigid closure by one slide along the known unit ``sign * direction``."""
    known = _offset(offset)

    def slide(params: Params) -> ScalarResult:
        cx, cy = known(params)
        ux, uy = params[direction]
        wx, wy = sign * ux, sign * uy
        gap = abs(cx * wy - cy * wx)
        if gap <= tol:
            return (), (-(cx * wx + cy * wy),), *_finish(_CLOSED, gap, tol - gap)
        return (), (0.0,), *_finish(_UNREACHABLE, gap, tol - gap)
    return slide
