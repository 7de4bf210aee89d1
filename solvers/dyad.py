"""Closed-form solvers: a loop closed by two unknowns (a dyad), or by one.

A cycle whose only unknowns are two link rotations is an **RRR dyad**:
``c + R(θ1) v1 + R(θ2) v2 = 0`` says that the two segments ``w1 = R(θ1) v1``
and ``w2 = R(θ2) v2`` (lengths ``l1``, ``l2``) add up to the known span
``D = -c``. That covers a five-bar with both cranks set, a four-bar's coupler
and rocker, and any loop of placed links closed by two more. ``w1`` is the
intersection of two circles; in the form of seed-math section 1.3(a), with
the area of the triangle (l1, l2, d) from the factored Heron product

.. math:: Δ = [(l_1 + l_2)^2 - d^2]\\,[d^2 - (l_1 - l_2)^2],
          \\qquad w_1 = \\frac{(d^2 + l_1^2 - l_2^2)\\,D + σ \\sqrt{Δ}\\, D^{\\perp}}{2 d^2},

which needs no angle, no half-angle tangent (so nothing divides by zero at
the paper's A = 0 or D = 0) and loses no digits near the stretched or folded
singularity (each factor of Δ is one subtraction of distances). ``σ`` is the
assembly mode: the sign of ``D × w1`` in the reference pose, kept at every
input. The reachable set is ``|l1 - l2| ≤ d ≤ l1 + l2``; outside it the gap
is how far ``d`` is from that interval; ``d = 0`` with ``l1 = l2`` is
indeterminate (the pair can spin).

With one rotation and one slide the cycle is an **RRP dyad** (slider-crank:
``c + R(θ) v + s w = 0``, a circle cut by a line) or an **RPR dyad** (the
slide turns with the link: ``c + R(θ)(v + s u) = 0``). With a single
unknown it is a **rigid** closure (a link between two placed pins), which
over-determines the unknown and closes only where the geometry is special.

References
----------
Norton, R. L. (2004) *Design of Machinery*, 3rd ed., ch. 4 (position analysis
of linkages by vector loops). Seed-math section 1 (corrections to the
five-bar formulas of Rajashekhar et al.).

Each solver also has a **scalar** form for one pose (:meth:`DyadRRR.scalar`
and the others): the same arithmetic on Python floats, its constants taken
from the problem once, which a single pose needs far faster than numpy's
per-call overhead allows.

Examples
--------
Two unit bars from the origin reaching (1.5, 0), apex above the span:

>>> import numpy as np
>>> (wx, wy), reach, margin = circle_intersection((0.0, 0.0), (1.5, 0.0), 1.0, 1.0, +1)
>>> round(float(wx), 6), round(float(wy), 6), bool(reach), float(margin)
(0.75, 0.661438, True, 0.5)
"""

from __future__ import annotations

import math
import operator
from collections.abc import Callable, Mapping

import numpy as np

from .base import BlockResult, Lazy, LoopProblem, Status, Vector
from .branches import follow_nearest, mode_signs

__all__ = ["circle_intersection", "DyadRRR", "DyadRRP", "DyadRPR", "RigidClosure", "SINGULAR_TOLERANCE",
           "OVERDETERMINED_TOLERANCE", "ScalarResult", "ScalarSolve"]

#: A loop that misses closing by less than this (times the mechanism's size)
#: is closed at the singularity (round-off makes a stretched dyad's Δ -1e-30).
SINGULAR_TOLERANCE = 1e-12

#: Over-determined closures (rigid links between placed pins) close when they
#: miss by less than this times the size: files are compared to 1e-6 of it.
OVERDETERMINED_TOLERANCE = 1e-6

#: One pose's closure: ``(rotations, slides, status, gap, margin)``, the fields of a
#: :class:`~solvers.base.BlockResult` as floats (``rotations`` as ``(cos, sin)`` pairs).
ScalarResult = tuple[tuple[tuple[float, float], ...], tuple[float, ...], int, float, float]

#: A scalar closure: the problem's parameters (floats) to its :data:`ScalarResult`.
ScalarSolve = Callable[[Mapping], ScalarResult]

_CLOSED, _UNREACHABLE, _INDETERMINATE = int(Status.CLOSED), int(Status.UNREACHABLE), int(Status.INDETERMINATE)


def circle_intersection(p, q, r1: float, r2: float, sigma: int, tolerance: float = 1e-12):
    """Intersect the circle of radius ``r1`` about ``p`` with that of ``r2`` about ``q``.

    Parameters
    ----------
    p, q : (array_like, array_like)
        Centres as ``(x, y)``; arrays broadcast.
    r1, r2 : float
        Radii (positive).
    sigma : {+1, -1}
        Which intersection: the one to the left (+1) or right (-1) of the
        directed line ``p -> q``.
    tolerance : float
        Spans missing the reachable interval by less than this are clamped
        onto it (the singular, collinear configuration).

    Returns
    -------
    point : (ndarray, ndarray)
        The intersection (``p`` where there is none).
    reachable : ndarray of bool
    margin : ndarray
        ``min(r1 + r2 - d, d - |r1 - r2|)``: positive inside the reachable
        interval, minus the gap outside it.
    """
    px, py = (np.asarray(c, dtype=float) for c in p)
    dx = np.asarray(q[0], dtype=float) - px
    dy = np.asarray(q[1], dtype=float) - py
    (wx, wy), status, margin = _two_segments(dx, dy, float(r1), float(r2), sigma, tolerance)
    reach = status == Status.CLOSED
    return (px + wx, py + wy), reach, margin


def _two_segments(dx, dy, l1: float, l2: float, sigma: int, tol: float):
    """``w1`` with ``|w1| = l1`` and ``|D - w1| = l2``, the triangle turning as ``sigma``."""
    d2 = dx * dx + dy * dy
    d = np.sqrt(d2)
    total, diff = l1 + l2, abs(l1 - l2)
    outer = total - d
    inner = d - diff
    margin = np.minimum(outer, inner)
    reach = margin >= -tol
    indeterminate = (d <= tol) & (diff <= tol)
    area16 = np.maximum(outer, 0.0) * (total + d) * np.maximum(inner, 0.0) * (d + diff)
    safe = np.where(d2 > 0.0, d2, 1.0)
    along = (d2 + (l1 * l1 - l2 * l2)) / (2.0 * safe)
    across = sigma * np.sqrt(area16) / (2.0 * safe)
    closed = reach & ~indeterminate
    wx = np.where(closed, along * dx - across * dy, 0.0)
    wy = np.where(closed, along * dy + across * dx, 0.0)
    status = np.where(closed, Status.CLOSED, np.where(indeterminate, Status.INDETERMINATE, Status.UNREACHABLE))
    return (wx, wy), status.astype(np.int8), margin


def _rotation_onto(v: Vector, wx, wy, scale2: float, closed):
    """Cosine and sine of the rotation taking ``v`` onto ``w`` (``scale2 = |v| |w|``)."""
    cos = (v[0] * wx + v[1] * wy) / scale2
    sin = (v[0] * wy - v[1] * wx) / scale2
    return np.where(closed, cos, 1.0), np.where(closed, sin, 0.0)


def _offset(problem: LoopProblem, params: Mapping):
    key = problem.cycles[0].offset
    if key is None:
        return np.zeros(()), np.zeros(())
    x, y = params[key]
    return np.asarray(x, dtype=float), np.asarray(y, dtype=float)


def _reference_offset(problem: LoopProblem) -> Vector:
    key = problem.cycles[0].offset
    return (0.0, 0.0) if key is None else tuple(problem.reference[key])


def _segments(problem: LoopProblem, angle: int) -> Vector:
    """Sum of the fixed segments turned by rotation ``angle`` in the only cycle."""
    x = sum(t.sign * t.vector[0] for t in problem.cycles[0].terms if t.angle == angle and t.slide is None)
    y = sum(t.sign * t.vector[1] for t in problem.cycles[0].terms if t.angle == angle and t.slide is None)
    return (float(x), float(y))


def _direction(problem: LoopProblem, params: Mapping):
    """The known slide direction of the only slide term, with its sign."""
    term = _slide_term(problem)
    wx, wy = (term.sign * np.asarray(a, dtype=float) for a in params[term.direction])
    return wx, wy


def _mode(value: float, tol: float) -> int:
    # a reference drawn exactly at the singularity has no side: take +1
    return -1 if value < -tol else 1


def _finish(problem, rotations, slides, status, gap, margin, modes=None) -> BlockResult:
    closed = status == Status.CLOSED
    return BlockResult(
        rotations=tuple(rotations),
        slides=tuple(slides),
        status=status.astype(np.int8),
        gap=np.where(closed, 0.0, np.maximum(gap, 0.0)),
        margin=np.where(closed, np.maximum(margin, 0.0), 0.0),
        modes=modes,
    )


def _scalar_offset(problem: LoopProblem) -> Callable[[Mapping], tuple[float, float]]:
    """The known offset of the only cycle, from float parameters."""
    key = problem.cycles[0].offset
    if key is None:
        return lambda params: (0.0, 0.0)
    return operator.itemgetter(key)


def _scalar_rotation(v: Vector, wx: float, wy: float, scale2: float) -> tuple[float, float]:
    """:func:`_rotation_onto` of one closed pose."""
    return (v[0] * wx + v[1] * wy) / scale2, (v[0] * wy - v[1] * wx) / scale2


def _scalar_finish(status: int, gap: float, margin: float) -> tuple[int, float, float]:
    """The gap and margin of :func:`_finish` for one pose."""
    if status == _CLOSED:
        return status, 0.0, max(margin, 0.0)
    return status, max(gap, 0.0), 0.0


def _between(x, y, source):
    """Unit directions halfway between the vectors ``(x, y)`` at ``source[:, 0]`` and ``source[:, 1]``.

    Where there is no second sample (-1), or the two are opposite, the first one's direction.
    """
    first, second = source[:, 0], source[:, 1]
    ax, ay = x[first], y[first]
    na = np.hypot(ax, ay)
    ax, ay = ax / np.where(na > 0, na, 1.0), ay / np.where(na > 0, na, 1.0)
    has = second >= 0
    bx, by = np.where(has, x[second], 0.0), np.where(has, y[second], 0.0)
    nb = np.hypot(bx, by)
    mx = ax + np.where(nb > 0, bx / np.where(nb > 0, nb, 1.0), 0.0)
    my = ay + np.where(nb > 0, by / np.where(nb > 0, nb, 1.0), 0.0)
    nm = np.hypot(mx, my)
    use = nm > 1e-9
    return np.where(use, mx / np.where(use, nm, 1.0), ax), np.where(use, my / np.where(use, nm, 1.0), ay)


def _along_path(path: bool, *arrays) -> tuple | None:
    """The arrays as one-dimensional samples when they are a path of two or more, else None."""
    if not path:
        return None
    flat = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in arrays))
    if flat[0].ndim != 1 or flat[0].size < 2:
        return None
    return tuple(np.array(a) for a in flat)


class _Analytic:
    """Closed-form solvers; each keeps the assembly mode ``mode(problem)`` (+1 or -1)."""

    analytic = True

    def singular_reference(self, problem: LoopProblem, scale: float) -> bool:
        """True when the reference pose is drawn at the singularity (no mode to keep)."""
        return False


class DyadRRR(_Analytic):
    """Two unknown rotations in one cycle: circle-circle intersection (RRR dyad)."""

    name = "dyad-rrr"

    def supports(self, problem: LoopProblem) -> bool:
        if len(problem.cycles) != 1 or problem.slides or problem.relations or len(problem.angles) != 2:
            return False
        return all(np.hypot(*_segments(problem, k)) > 0 for k in (0, 1))

    def _reference_cross(self, problem: LoopProblem) -> float:
        cx, cy = _reference_offset(problem)
        v1 = _segments(problem, 0)
        return (-cx) * v1[1] - (-cy) * v1[0]

    def mode(self, problem: LoopProblem, scale: float = 1.0) -> int:
        return _mode(self._reference_cross(problem), SINGULAR_TOLERANCE * scale * scale)

    def singular_reference(self, problem: LoopProblem, scale: float) -> bool:
        return abs(self._reference_cross(problem)) <= SINGULAR_TOLERANCE * scale * scale

    def solve(self, problem: LoopProblem, params: Mapping, *, scale: float = 1.0, guess=None,
              path: bool = False, detail: bool = True) -> BlockResult:
        """Solve every sample at once; along a path (``path``) follow the nearest branch.

        ``guess`` is not needed. Along a path the ends of the dyad may pass
        through each other (equal links: both branches meet there); the
        links then keep their direction and the path goes on in the mode
        nearest its previous pose (``modes`` of the result).
        """
        v1, v2 = _segments(problem, 0), _segments(problem, 1)
        l1, l2 = float(np.hypot(*v1)), float(np.hypot(*v2))
        cx, cy = _offset(problem, params)
        if not detail and not path and (np.ndim(cx) or np.ndim(cy)):
            return self._lean(v1, v2, l1, l2, cx, cy, self.mode(problem, scale), SINGULAR_TOLERANCE * scale)
        dx, dy = -cx, -cy
        sigma, tol = self.mode(problem, scale), SINGULAR_TOLERANCE * scale
        modes = None
        spans = _along_path(path, dx, dy)
        if spans is not None:
            dx, dy = spans
        (w1x, w1y), status, margin = _two_segments(dx, dy, l1, l2, sigma, tol)
        w2x, w2y = dx - w1x, dy - w1y
        if spans is not None:
            # the other intersection is the mirror image of w1 across the span
            along = (w1x * dx + w1y * dy) / np.where(status == Status.CLOSED, dx * dx + dy * dy, 1.0)
            fx, fy = 2.0 * along * dx - w1x, 2.0 * along * dy - w1y
            free = status == Status.INDETERMINATE
            other, source = follow_nearest((w1x, w1y, w2x, w2y), (fx, fy, dx - fx, dy - fy),
                                           status == Status.CLOSED, free)
            w1x, w1y = np.where(other, fx, w1x), np.where(other, fy, w1y)
            w2x, w2y = dx - w1x, dy - w1y
            # coincident ends crossed along the path: the links turn the way between their neighbours
            kept = np.flatnonzero(source[:, 0] >= 0)
            ux, uy = _between(w1x, w1y, source[kept])
            w1x[kept], w1y[kept] = l1 * ux, l1 * uy
            w2x[kept], w2y[kept] = -l2 * ux, -l2 * uy
            status[kept] = Status.CLOSED
            modes = mode_signs(sigma, other)
        closed = status == Status.CLOSED
        r1 = _rotation_onto(v1, w1x, w1y, l1 * l1, closed)
        r2 = _rotation_onto(v2, w2x, w2y, l2 * l2, closed)
        gap = np.where(status == Status.UNREACHABLE, -margin, 0.0)
        return _finish(problem, (r1, r2), (), status, gap, margin, modes)

    def scalar(self, problem: LoopProblem, scale: float = 1.0) -> ScalarSolve:
        """The closure of one pose on floats (the arithmetic of :meth:`solve`).

        >>> from solvers.base import Cycle, LoopProblem, Term
        >>> p = LoopProblem(("b", "c"), (), (Cycle((Term((0.0, 1.0), angle=0), Term((1.0, 0.0), angle=1)), "c0"),),
        ...                 reference={"c0": (-1.0, -1.0)})
        >>> rotations, slides, status, gap, margin = DyadRRR().scalar(p)({"c0": (-1.0, -1.0)})
        >>> [round(v, 12) for pair in rotations for v in pair], status, gap, round(margin, 12)
        ([1.0, 0.0, 1.0, 0.0], 0, 0.0, 0.585786437627)
        """
        v1, v2 = _segments(problem, 0), _segments(problem, 1)
        l1, l2 = float(np.hypot(*v1)), float(np.hypot(*v2))
        sigma, tol = self.mode(problem, scale), SINGULAR_TOLERANCE * scale
        total, diff = l1 + l2, abs(l1 - l2)
        squares, s1, s2 = l1 * l1 - l2 * l2, l1 * l1, l2 * l2
        offset = _scalar_offset(problem)
        sqrt = math.sqrt

        def solve(params: Mapping) -> ScalarResult:
            cx, cy = offset(params)
            dx, dy = -cx, -cy
            d2 = dx * dx + dy * dy
            d = sqrt(d2)
            outer, inner = total - d, d - diff
            margin = min(outer, inner)
            if d <= tol and diff <= tol:
                return ((1.0, 0.0), (1.0, 0.0)), (), _INDETERMINATE, 0.0, 0.0
            if margin < -tol:
                return ((1.0, 0.0), (1.0, 0.0)), (), _UNREACHABLE, max(-margin, 0.0), 0.0
            area16 = max(outer, 0.0) * (total + d) * max(inner, 0.0) * (d + diff)
            safe = d2 if d2 > 0.0 else 1.0
            along = (d2 + squares) / (2.0 * safe)
            across = sigma * sqrt(area16) / (2.0 * safe)
            w1x, w1y = along * dx - across * dy, along * dy + across * dx
            r1 = _scalar_rotation(v1, w1x, w1y, s1)
            r2 = _scalar_rotation(v2, dx - w1x, dy - w1y, s2)
            return (r1, r2), (), _CLOSED, 0.0, max(margin, 0.0)
        return solve

    @staticmethod
    def _lean(v1, v2, l1, l2, cx, cy, sigma, tol) -> BlockResult:
        """The same closed form with the fewest array operations (for sweeps).

        The reachable test compares squared spans (no square root), Δ comes
        from them directly, the span ``D = -c`` is never negated (its sign is
        folded into the formulas), rotations are computed when first used,
        there are no margins or gaps, and samples that do not close keep
        finite values the caller masks out.
        """
        cx, cy = np.broadcast_arrays(cx, cy)
        d2 = cx * cx
        d2 += cy * cy
        total, diff = l1 + l2, abs(l1 - l2)
        closed = d2 <= (total + tol) ** 2
        if diff > tol:
            closed &= d2 >= (diff - tol) ** 2
        else:
            closed &= d2 > tol * tol  # coincident ends of equal links: indeterminate
        area = total * total - d2
        area *= d2 - diff * diff
        np.maximum(area, 0.0, out=area)
        np.sqrt(area, out=area)
        inv = np.maximum(d2, tol * tol)
        np.divide(-0.5, inv, out=inv)          # -1 / (2 d^2): the minus is D = -c
        across = area
        across *= inv
        if sigma < 0:
            np.negative(across, out=across)
        # w1 = along D + across perp(D) with D = -c, along = (d^2 + l1^2 - l2^2) / (2 d^2)
        if l1 == l2:
            w1x = cx * -0.5
            w1x -= across * cy
            w1y = cy * -0.5
            w1y += across * cx
        else:
            along = (l1 * l1 - l2 * l2) * inv
            along -= 0.5
            w1x = along * cx
            w1x -= across * cy
            w1y = along * cy
            w1y += across * cx

        def first():
            a, b = v1[0] / (l1 * l1), v1[1] / (l1 * l1)
            return a * w1x + b * w1y, a * w1y - b * w1x

        def second():
            a, b = v2[0] / (l2 * l2), v2[1] / (l2 * l2)
            w2x, w2y = -cx - w1x, -cy - w1y
            return a * w2x + b * w2y, a * w2y - b * w2x

        zero = np.zeros(())
        return BlockResult((Lazy(first), Lazy(second)), (), (~closed).astype(np.int8), zero, zero,
                           closed_mask=closed)


def _slide_term(problem: LoopProblem):
    terms = [t for t in problem.cycles[0].terms if t.slide is not None]
    return terms[0] if len(terms) == 1 else None


class DyadRRP(_Analytic):
    """One rotation and one slide along a known line: circle-line intersection (slider-crank)."""

    name = "dyad-rrp"

    def supports(self, problem: LoopProblem) -> bool:
        if len(problem.cycles) != 1 or problem.relations or len(problem.angles) != 1 or len(problem.slides) != 1:
            return False
        term = _slide_term(problem)
        return term is not None and term.angle is None and np.hypot(*_segments(problem, 0)) > 0

    def _reference_along(self, problem: LoopProblem) -> float:
        cx, cy = _reference_offset(problem)
        wx, wy = _direction(problem, problem.reference)
        return float(cx * wx + cy * wy)

    def mode(self, problem: LoopProblem, scale: float = 1.0) -> int:
        # s = -c.w + σ root vanishes in the reference pose, so σ = sign(c.w) there
        return _mode(self._reference_along(problem), SINGULAR_TOLERANCE * scale)

    def singular_reference(self, problem: LoopProblem, scale: float) -> bool:
        return abs(self._reference_along(problem)) <= SINGULAR_TOLERANCE * scale

    def solve(self, problem: LoopProblem, params: Mapping, *, scale: float = 1.0, guess=None,
              path: bool = False, detail: bool = True) -> BlockResult:
        """Solve every sample at once; along a path (``path``) follow the nearest branch."""
        v = _segments(problem, 0)
        length = float(np.hypot(*v))
        cx, cy = _offset(problem, params)
        wx, wy = _direction(problem, params)
        sigma, modes = self.mode(problem, scale), None
        spans = _along_path(path, cx, cy, wx, wy)
        if spans is not None:
            cx, cy, wx, wy = spans
        along = cx * wx + cy * wy
        off_line = np.abs(cx * wy - cy * wx)  # distance of the line from the crank pin
        margin = length - off_line
        closed = margin >= -SINGULAR_TOLERANCE * scale
        root = np.sqrt(np.maximum(margin, 0.0) * (length + off_line))
        s = np.where(closed, -along + sigma * root, 0.0)
        if spans is not None:
            flip = np.where(closed, -along - sigma * root, 0.0)
            other, _ = follow_nearest((-cx - s * wx, -cy - s * wy, s), (-cx - flip * wx, -cy - flip * wy, flip),
                                      closed)
            s = np.where(other, flip, s)
            modes = mode_signs(sigma, other)
        tx, ty = -cx - s * wx, -cy - s * wy
        rot = _rotation_onto(v, tx, ty, length * length, closed)
        status = np.where(closed, Status.CLOSED, Status.UNREACHABLE)
        return _finish(problem, (rot,), (s,), status, -margin, margin, modes)

    def scalar(self, problem: LoopProblem, scale: float = 1.0) -> ScalarSolve:
        """The closure of one pose on floats (the arithmetic of :meth:`solve`)."""
        v = _segments(problem, 0)
        length = float(np.hypot(*v))
        sigma, tol = self.mode(problem, scale), SINGULAR_TOLERANCE * scale
        term = _slide_term(problem)
        key, sign = term.direction, term.sign
        offset = _scalar_offset(problem)

        def solve(params: Mapping) -> ScalarResult:
            cx, cy = offset(params)
            ux, uy = params[key]
            wx, wy = sign * ux, sign * uy
            along = cx * wx + cy * wy
            off_line = abs(cx * wy - cy * wx)
            margin = length - off_line
            if margin < -tol:
                return ((1.0, 0.0),), (0.0,), *_scalar_finish(_UNREACHABLE, -margin, margin)
            root = math.sqrt(max(margin, 0.0) * (length + off_line))
            s = -along + sigma * root
            rot = _scalar_rotation(v, -cx - s * wx, -cy - s * wy, length * length)
            return (rot,), (s,), *_scalar_finish(_CLOSED, -margin, margin)
        return solve


class DyadRPR(_Analytic):
    """One rotation whose link carries the slide: ``c + R(θ)(v + s u) = 0`` (inverted slider)."""

    name = "dyad-rpr"

    def supports(self, problem: LoopProblem) -> bool:
        if len(problem.cycles) != 1 or problem.relations or len(problem.angles) != 1 or len(problem.slides) != 1:
            return False
        term = _slide_term(problem)
        return term is not None and term.angle == 0

    def _geometry(self, problem):
        v = _segments(problem, 0)
        term = _slide_term(problem)
        u = (term.sign * term.vector[0], term.sign * term.vector[1])
        return v, u, v[0] * u[0] + v[1] * u[1], abs(v[0] * u[1] - v[1] * u[0])

    def mode(self, problem: LoopProblem, scale: float = 1.0) -> int:
        return _mode(self._geometry(problem)[2], SINGULAR_TOLERANCE * scale)

    def singular_reference(self, problem: LoopProblem, scale: float) -> bool:
        return abs(self._geometry(problem)[2]) <= SINGULAR_TOLERANCE * scale

    def solve(self, problem: LoopProblem, params: Mapping, *, scale: float = 1.0, guess=None,
              path: bool = False, detail: bool = True) -> BlockResult:
        """Solve every sample at once; along a path (``path``) follow the nearest branch."""
        v, u, along, off_line = self._geometry(problem)
        cx, cy = _offset(problem, params)
        sigma, modes = self.mode(problem, scale), None
        spans = _along_path(path, cx, cy)
        if spans is not None:
            cx, cy = spans
        d = np.sqrt(cx * cx + cy * cy)
        tol = SINGULAR_TOLERANCE * scale
        margin = d - off_line
        indeterminate = (d <= tol) & (off_line <= tol)
        closed = (margin >= -tol) & ~indeterminate
        root = np.sqrt(np.maximum(margin, 0.0) * (d + off_line))
        safe = np.where(closed, d * d, 1.0)

        def turn(slide):
            # rotate v + s u onto -c: cos = e.(-c)/d^2, sin = e x (-c)/d^2
            ex, ey = v[0] + slide * u[0], v[1] + slide * u[1]
            return (np.where(closed, -(ex * cx + ey * cy) / safe, 1.0),
                    np.where(closed, -(ex * cy - ey * cx) / safe, 0.0))

        s = np.where(closed, -along + sigma * root, 0.0)
        cos, sin = turn(s)
        status = np.where(closed, Status.CLOSED, np.where(indeterminate, Status.INDETERMINATE, Status.UNREACHABLE))
        if spans is not None:
            flip = np.where(closed, -along - sigma * root, 0.0)
            fcos, fsin = turn(flip)
            other, source = follow_nearest((cos * v[0] - sin * v[1], sin * v[0] + cos * v[1], s),
                                           (fcos * v[0] - fsin * v[1], fsin * v[0] + fcos * v[1], flip),
                                           closed, indeterminate)
            s, cos, sin = np.where(other, flip, s), np.where(other, fcos, cos), np.where(other, fsin, sin)
            # the ends coincide on the slide's line crossed along the path: the link turns the way
            # between its neighbours
            kept = np.flatnonzero(source[:, 0] >= 0)
            cos[kept], sin[kept] = _between(cos, sin, source[kept])
            s[kept] = -along
            status[kept] = Status.CLOSED
            modes = mode_signs(sigma, other)
        gap = np.where(status == Status.UNREACHABLE, -margin, 0.0)
        return _finish(problem, ((cos, sin),), (s,), status, gap, margin, modes)

    def scalar(self, problem: LoopProblem, scale: float = 1.0) -> ScalarSolve:
        """The closure of one pose on floats (the arithmetic of :meth:`solve`)."""
        v, u, along, off_line = self._geometry(problem)
        sigma, tol = self.mode(problem, scale), SINGULAR_TOLERANCE * scale
        offset = _scalar_offset(problem)

        def solve(params: Mapping) -> ScalarResult:
            cx, cy = offset(params)
            d = math.sqrt(cx * cx + cy * cy)
            margin = d - off_line
            if d <= tol and off_line <= tol:
                return ((1.0, 0.0),), (0.0,), *_scalar_finish(_INDETERMINATE, 0.0, margin)
            if margin < -tol:
                return ((1.0, 0.0),), (0.0,), *_scalar_finish(_UNREACHABLE, -margin, margin)
            root = math.sqrt(max(margin, 0.0) * (d + off_line))
            s = -along + sigma * root
            ex, ey = v[0] + s * u[0], v[1] + s * u[1]
            safe = d * d
            rot = (-(ex * cx + ey * cy) / safe, -(ex * cy - ey * cx) / safe)
            return (rot,), (s,), *_scalar_finish(_CLOSED, 0.0, margin)
        return solve


class RigidClosure(_Analytic):
    """A single unknown closing a cycle (over-determined: a link between two placed pins)."""

    name = "rigid"

    def supports(self, problem: LoopProblem) -> bool:
        if len(problem.cycles) != 1 or problem.relations or problem.unknowns != 1:
            return False
        if problem.angles:
            return np.hypot(*_segments(problem, 0)) > 0 and _slide_term(problem) is None
        term = _slide_term(problem)
        return term is not None and term.angle is None

    def mode(self, problem: LoopProblem, scale: float = 1.0) -> int:
        return 1

    def solve(self, problem: LoopProblem, params: Mapping, *, scale: float = 1.0, guess=None,
              path: bool = False, detail: bool = True) -> BlockResult:
        """Solve every sample at once, in the least-squares sense."""
        cx, cy = _offset(problem, params)
        tol = OVERDETERMINED_TOLERANCE * scale
        if problem.angles:
            v = _segments(problem, 0)
            length = float(np.hypot(*v))
            d = np.sqrt(cx * cx + cy * cy)
            gap = np.abs(d - length)
            closed = (gap <= tol) & (d > 0)
            safe = np.where(closed, length * d, 1.0)
            rot = _rotation_onto(v, -cx, -cy, safe, closed)
            status = np.where(closed, Status.CLOSED, Status.UNREACHABLE)
            return _finish(problem, (rot,), (), status, gap, tol - gap)
        wx, wy = _direction(problem, params)
        gap = np.abs(cx * wy - cy * wx)
        closed = gap <= tol
        s = np.where(closed, -(cx * wx + cy * wy), 0.0)
        status = np.where(closed, Status.CLOSED, Status.UNREACHABLE)
        return _finish(problem, (), (s,), status, gap, tol - gap)

    def scalar(self, problem: LoopProblem, scale: float = 1.0) -> ScalarSolve:
        """The closure of one pose on floats (the arithmetic of :meth:`solve`)."""
        tol = OVERDETERMINED_TOLERANCE * scale
        offset = _scalar_offset(problem)
        if problem.angles:
            v = _segments(problem, 0)
            length = float(np.hypot(*v))

            def turn(params: Mapping) -> ScalarResult:
                cx, cy = offset(params)
                d = math.sqrt(cx * cx + cy * cy)
                gap = abs(d - length)
                if gap <= tol and d > 0:
                    rot = _scalar_rotation(v, -cx, -cy, length * d)
                    return (rot,), (), *_scalar_finish(_CLOSED, gap, tol - gap)
                return ((1.0, 0.0),), (), *_scalar_finish(_UNREACHABLE, gap, tol - gap)
            return turn
        term = _slide_term(problem)
        key, sign = term.direction, term.sign

        def slide(params: Mapping) -> ScalarResult:
            cx, cy = offset(params)
            ux, uy = params[key]
            wx, wy = sign * ux, sign * uy
            gap = abs(cx * wy - cy * wx)
            if gap <= tol:
                return (), (-(cx * wx + cy * wy),), *_scalar_finish(_CLOSED, gap, tol - gap)
            return (), (0.0,), *_scalar_finish(_UNREACHABLE, gap, tol - gap)
        return slide
