"""Reading a one-cycle problem: what every closed form takes from its terms.

A closed-form solver (:mod:`solvers.dyad`) closes a problem of a single
cycle ``c + Σ terms = 0``. Before any arithmetic it needs the same few facts
of that cycle: the fixed segment each unknown rotation turns (the sum of its
terms), the one slide term if there is one, the known offset ``c`` and slide
direction (from the parameters, or from the reference pose for the assembly
mode), and, afterwards, the shared way a result is finished (no gap where
closed, no margin where not). The scalar forms (:mod:`solvers.scalar`) and
the branch continuation (:mod:`solvers.branches`) read the same facts here.

Examples
--------
The cycle of two unit bars from the origin reaching the point (1, 1):

>>> from solvers.base import Cycle, LoopProblem, Term
>>> p = LoopProblem(("b", "c"), (), (Cycle((Term((0.0, 1.0), angle=0), Term((1.0, 0.0), angle=1)), "c0"),),
...                 reference={"c0": (-1.0, -1.0)})
>>> segments(p, 0), segments(p, 1), reference_offset(p), slide_term(p) is None
((0.0, 1.0), (1.0, 0.0), (-1.0, -1.0), True)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .base import BlockResult, BoolArray, FloatArray, LoopProblem, Params, Status, StatusArray, Term, Vector

__all__ = ["SINGULAR_TOLERANCE", "OVERDETERMINED_TOLERANCE", "segments", "slide_term", "KnownSlide",
           "known_slide", "offset",
           "reference_offset", "direction", "mode_sign", "rotation_onto", "finish"]

#: A loop that misses closing by less than this (times the mechanism's size)
#: is closed at the singularity (round-off makes a stretched dyad's Δ -1e-30).
SINGULAR_TOLERANCE = 1e-12

#: Over-determined closures (rigid links between placed pins) close when they
#: miss by less than this times the size: files are compared to 1e-6 of it.
OVERDETERMINED_TOLERANCE = 1e-6


def segments(problem: LoopProblem, angle: int) -> Vector:
    """Sum of the fixed segments turned by rotation ``angle`` in the only cycle."""
    turned = [t.vector for t in problem.cycles[0].terms if t.angle == angle and t.slide is None]
    signs = [t.sign for t in problem.cycles[0].terms if t.angle == angle and t.slide is None]
    x = sum(sign * v[0] for sign, v in zip(signs, turned, strict=True) if v is not None)
    y = sum(sign * v[1] for sign, v in zip(signs, turned, strict=True) if v is not None)
    return (float(x), float(y))


def slide_term(problem: LoopProblem) -> Term | None:
    """The only slide term of the only cycle (None when there is none, or several)."""
    terms = [t for t in problem.cycles[0].terms if t.slide is not None]
    return terms[0] if len(terms) == 1 else None


@dataclass(frozen=True, slots=True)
class KnownSlide:
    """A slide along a known direction: the parameter ``direction`` holds the unit axis, times ``sign``."""

    direction: str
    sign: int


def known_slide(problem: LoopProblem) -> KnownSlide:
    """The only slide term of the only cycle, along a known direction (ValueError if there is none).

    >>> from solvers.base import Cycle, LoopProblem, Term
    >>> slider = LoopProblem(("crank",), ("s",), (Cycle((Term((1.0, 0.0), angle=0),
    ...                      Term(None, slide=0, direction="u", sign=-1)), "c0"),), label="L1")
    >>> known_slide(slider)
    KnownSlide(direction='u', sign=-1)
    >>> known_slide(LoopProblem(("b",), (), (Cycle((Term((1.0, 0.0), angle=0),), "c0"),), label="L2"))
    Traceback (most recent call last):
    ...
    ValueError: L2 has no slide along a known direction
    """
    term = slide_term(problem)
    if term is None or term.direction is None:
        raise ValueError(f"{problem.label or 'the problem'} has no slide along a known direction")
    return KnownSlide(term.direction, term.sign)


def offset(problem: LoopProblem, params: Params) -> tuple[FloatArray, FloatArray]:
    """The known offset ``c`` of the only cycle, as arrays (0 when the cycle has none)."""
    key = problem.cycles[0].offset
    if key is None:
        return np.zeros(()), np.zeros(())
    x, y = params[key]
    return np.asarray(x, dtype=float), np.asarray(y, dtype=float)


def reference_offset(problem: LoopProblem) -> Vector:
    """The offset ``c`` in the reference pose."""
    key = problem.cycles[0].offset
    return (0.0, 0.0) if key is None else problem.reference_vector(key)


def direction(problem: LoopProblem, params: Params) -> tuple[FloatArray, FloatArray]:
    """The known slide direction of the only slide term, with its sign."""
    term = known_slide(problem)
    x, y = params[term.direction]
    return term.sign * np.asarray(x, dtype=float), term.sign * np.asarray(y, dtype=float)


def mode_sign(value: float, tol: float) -> int:
    """The assembly mode (+1 or -1) read from a signed reference quantity."""
    # a reference drawn exactly at the singularity has no side: take +1
    return -1 if value < -tol else 1


def rotation_onto(v: Vector, wx: FloatArray, wy: FloatArray, scale2: float | FloatArray,
                  closed: BoolArray) -> tuple[FloatArray, FloatArray]:
    """Cosine and sine of the rotation taking ``v`` onto ``w`` (``scale2 = |v| |w|``); 1, 0 where not closed."""
    cos = (v[0] * wx + v[1] * wy) / scale2
    sin = (v[0] * wy - v[1] * wx) / scale2
    return np.where(closed, cos, 1.0), np.where(closed, sin, 0.0)


def finish(rotations: tuple[tuple[FloatArray, FloatArray], ...], slides: tuple[FloatArray, ...],
           status: StatusArray, gap: FloatArray, margin: FloatArray,
           modes: StatusArray | None = None) -> BlockResult:
    """The result: no gap where closed, no margin where not, neither negative."""
    closed = status == Status.CLOSED
    return BlockResult(
        rotations=rotations,
        slides=slides,
        status=status.astype(np.int8),
        gap=np.where(closed, 0.0, np.maximum(gap, 0.0)),
        margin=np.where(closed, np.maximum(margin, 0.0), 0.0),
        modes=modes,
    )
