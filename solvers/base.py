"""What a position solver is given and what it returns.

The assembly (:mod:`topo.kinematics.assembly`) cuts a mechanism into small closure
problems, solved one after another. Each :class:`LoopProblem` is one loop, or
several loops whose unknowns stay coupled, written as **vector-loop
equations**: every cycle of the problem is a sum of vector terms equal to
zero,

.. math:: c + \\sum_k R(\\theta_{a_k})\\, v_k + \\sum_k s_k\\, w_k = 0,

where the unknowns are link rotations ``θ`` (from the reference pose, so 0 in
the reference pose) and prismatic slides ``s`` (0 in the reference pose).
``v_k`` is a segment of an unknown link in its body frame (= the world frame
of the reference pose), ``c`` the known part of the cycle (the path through
links already placed) and ``w_k`` either a known slide direction or an axis
turning with an unknown link. Actuators inside a problem add linear
*relations* (``θ_a - θ_b = r`` or ``s = r``).

Known quantities arrive as numpy arrays that broadcast together (a grid of
actuator values keeps its axes, so a loop driven by two of four actuators is
solved on a two-dimensional grid only). A solver returns, per unknown
rotation, its cosine and sine, per unknown slide its value, and per sample a
status: closed in the reference assembly mode, unreachable (with the gap, how
far the loop is from closing), indeterminate, or closed in another assembly
mode ("other branch").

Examples
--------
A two-link problem: two unit bars from the origin must reach the point
(1.5, 0) (``c`` is minus the target).

>>> p = LoopProblem(angles=("b", "c"), slides=(),
...                 cycles=(Cycle((Term((0.0, 1.0), angle=0), Term((1.0, -1.0), angle=1)), "c0"),),
...                 reference={"c0": (-1.0, 0.0)})
>>> p.unknowns, p.equations
(2, 2)
"""

from __future__ import annotations

import enum
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np

__all__ = [
    "Term",
    "Cycle",
    "Relation",
    "LoopProblem",
    "Status",
    "BlockResult",
    "Lazy",
    "Vector",
    "UnknownSolverError",
]

Vector = tuple[float, float]


class UnknownSolverError(KeyError):
    """No solver of that name is registered (a :class:`KeyError`, so a :class:`LookupError`).

    ``topo`` turns it into its own :class:`topo.errors.UnknownNameError`
    (this package never imports ``topo``).

    >>> print(UnknownSolverError("fast", ("dyad-rrr", "newton")))
    unknown solver 'fast' (solvers: dyad-rrr, newton)
    """

    def __init__(self, name: str, known: tuple[str, ...]):
        super().__init__(name)
        self.name, self.known = name, known

    def __str__(self) -> str:
        return f"unknown solver {self.name!r} (solvers: {', '.join(self.known)})"


class Status(enum.IntEnum):
    """Outcome of a closure problem for one sample (stored as int8 arrays)."""

    CLOSED = 0          #: closed in the reference assembly mode
    UNREACHABLE = 1     #: cannot close: ``gap`` says how far it is
    INDETERMINATE = 2   #: closes in infinitely many ways (coincident dyad ends, equal links)
    OTHER_BRANCH = 3    #: closes, but only in another assembly mode
    UPSTREAM = 4        #: not attempted: a loop it depends on did not close


@dataclass(frozen=True, slots=True)
class Term:
    """One vector term of a cycle.

    Attributes
    ----------
    vector : (float, float) or None
        A segment of a link (or the unit slide axis) in the reference pose.
    angle : int or None
        Index of the unknown rotation turning ``vector``; None when the term
        is a slide along a known direction.
    slide : int or None
        Index of an unknown slide multiplying the term; None for a segment.
    direction : str or None
        Parameter holding a known unit slide direction (when ``angle`` is None).
    sign : {1, -1}
        Multiplies the whole term (a slide crossed against its axis).
    """

    vector: Vector | None
    angle: int | None = None
    slide: int | None = None
    direction: str | None = None
    sign: int = 1


@dataclass(frozen=True, slots=True)
class Cycle:
    """A cycle: ``offset + Σ terms = 0``; ``offset`` names a known vector parameter."""

    terms: tuple[Term, ...]
    offset: str | None = None


@dataclass(frozen=True, slots=True)
class Relation:
    """A linear relation from an actuator inside the problem.

    ``kind == "angle"``: ``θ[first] - θ[second] = value`` (radians);
    ``kind == "slide"``: ``s[first] = value``. ``value`` names a parameter.
    """

    kind: str
    first: int
    second: int | None
    value: str


@dataclass(frozen=True, slots=True)
class LoopProblem:
    """The closure problem of one loop or of several coupled loops.

    Attributes
    ----------
    angles : tuple of str
        Labels of the unknown rotations (link names).
    slides : tuple of str
        Labels of the unknown slides (prismatic pair names).
    cycles : tuple of Cycle
    relations : tuple of Relation
    reference : mapping
        Parameter values in the reference pose (the drawing), where every
        unknown is 0: vectors as ``(x, y)``, relation values as floats. The
        assembly mode is read from here.
    label : str
        Loop ids it closes, for messages (``"L1"``, ``"L2+L3"``).
    """

    angles: tuple[str, ...]
    slides: tuple[str, ...]
    cycles: tuple[Cycle, ...]
    relations: tuple[Relation, ...] = ()
    reference: Mapping[str, Vector | float] = field(default_factory=dict, compare=False, hash=False)
    label: str = ""

    def __post_init__(self):
        object.__setattr__(self, "reference", MappingProxyType(dict(self.reference)))

    @property
    def unknowns(self) -> int:
        """Number of scalar unknowns (rotations and slides)."""
        return len(self.angles) + len(self.slides)

    @property
    def equations(self) -> int:
        """Number of scalar equations (two per cycle, one per relation)."""
        return 2 * len(self.cycles) + len(self.relations)

    def key(self) -> tuple:
        """A hashable description of the equations (for caches)."""
        return (self.angles, self.slides, self.cycles, self.relations)


class Lazy:
    """A (cosine, sine) pair computed when first unpacked or indexed.

    >>> pair = Lazy(lambda: (1.0, 0.0))
    >>> c, s = pair
    >>> (c, s), pair[1]
    ((1.0, 0.0), 0.0)
    """

    __slots__ = ("_make", "_value")

    def __init__(self, make):
        self._make = make
        self._value = None

    def _get(self):
        if self._value is None:
            self._value = self._make()
            self._make = None
        return self._value

    def __iter__(self):
        return iter(self._get())

    def __getitem__(self, index):
        return self._get()[index]

    def __len__(self) -> int:
        return 2


@dataclass(frozen=True, slots=True)
class BlockResult:
    """What a solver returns for a problem, over samples that broadcast.

    Every array has the broadcast shape of the parameters it was given.

    Attributes
    ----------
    rotations : tuple of (ndarray, ndarray)
        Cosine and sine of each unknown rotation (1, 0 where not closed; a
        :class:`Lazy` pair may compute them when first used).
    slides : tuple of ndarray
        Each unknown slide (0 where not closed).
    status : ndarray of int8
        A :class:`Status` per sample.
    gap : ndarray
        How far the cycles are from closing (0 where closed), length units.
    margin : ndarray
        Distance to the nearest singularity where closed (0 elsewhere):
        for a dyad how much longer or shorter the span between its ends may
        get; for the Newton solver the smallest singular value of the
        Jacobian (a length, as the unknowns are angles and slides); for a
        rigid closure how much more mismatch it would accept.
    closed_mask : ndarray of bool, optional
        ``status == CLOSED``, when the solver has it at hand.
    modes : ndarray of int8, optional
        Along a path (``path=True``): the assembly mode of each sample (the
        solver's sign, +1 or -1; the drawn mode where nothing changed). A
        path may continue in the other mode where both branches meet, and
        ``status`` is then ``CLOSED`` on the branch followed. None away from
        a path (every sample is in the drawn mode or reported otherwise).
    """

    rotations: tuple[tuple[np.ndarray, np.ndarray], ...]
    slides: tuple[np.ndarray, ...]
    status: np.ndarray
    gap: np.ndarray
    margin: np.ndarray
    closed_mask: np.ndarray | None = None
    modes: np.ndarray | None = None

    @property
    def closed(self) -> np.ndarray:
        """True where the problem closed in the reference assembly mode."""
        return self.status == Status.CLOSED if self.closed_mask is None else self.closed_mask
