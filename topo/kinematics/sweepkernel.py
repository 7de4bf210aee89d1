"""A compiled grid sweep: the assembly plan written out as scalar loops and compiled with numba.

:func:`topo.kinematics.workspace.sweep` evaluates the plan on numpy arrays;
this module writes the same arithmetic, operation for operation, as plain
scalar Python code in nested loops over the actuators' grid values (one loop
per actuator, each quantity computed in the innermost loop of the actuators
it depends on: the two crank tips of a five-bar once per value of their own
crank), and compiles it with numba. It counts the reachable samples (overall
and per loop) and the bounds of every joint and point, nothing else: the
result is the numpy sweep's counts and bounds, bit for bit (the tests compare
both on every bundled mechanism the kernel covers), in a few bytes of memory.

numba is optional (``pip install topo-linkage[fast]``); without it, or for a plan
with a step the kernel does not cover (a Newton loop, an ``dyad-rpr`` or
``rigid`` closure, an actuator relation, a loop closed by placements alone),
:func:`compile_sweep` raises :class:`Unsupported` and the numpy sweep is
used. The trigonometry of the actuator values is done once per axis with
numpy, as the numpy sweep does it, so both work from the same numbers.

Examples
--------
>>> from topo.analysis import assembly_plan
>>> from topo.loader import load
>>> source = kernel_source(assembly_plan(load("five-bar")))
>>> next(line for line in source.splitlines() if line.startswith("def"))
'def kernel(a0, a1, counts, bounds):'
"""

from __future__ import annotations

import functools
import math
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

import solvers as solver_registry
from solvers.onecycle import SINGULAR_TOLERANCE
from solvers.onecycle import known_slide as _slide_term
from solvers.onecycle import segments as _segments
from topo import cache
from topo.errors import UsageError
from topo.kinematics.assembly import AssemblyPlan
from topo.kinematics.steps import Close, Place, PlacedPoint, Turn, Via
from topo.model import JointKind

__all__ = ["plan_sites", "Unsupported", "numba_available", "kernel_source", "compile_sweep", "CompiledSweep", "KERNELS"]

#: The choices of ``topo workspace --kernel``.
KERNELS = ("auto", "numpy", "numba")


def plan_sites(plan: AssemblyPlan) -> list[tuple[str, str, tuple[float, float], str | None]]:
    """(name, link, body coordinates, alias) of every pin and point.

    A point drawn exactly on a pin of its own link (a five-bar's tip on its
    apex) is that pin's position: ``alias`` names the pin, computed once.
    """
    m = plan.mechanism
    sites: list[tuple[str, str, tuple[float, float], str | None]] = [
        (pin, plan._first_link[pin], plan._local[(plan._first_link[pin], pin)], None) for pin in m.pins]
    for point in m.points:
        xy = plan._local[(point.link, point.name)]
        alias = next((pin for pin in m.link_pins(point.link) if plan._local.get((point.link, pin)) == xy), None)
        sites.append((point.name, point.link, xy, alias))
    return sites


class Unsupported(Exception):
    """The compiled kernel cannot sweep this plan (or numba is missing); the numpy sweep can."""


def numba_available() -> bool:
    """True when numba can be imported.

    >>> isinstance(numba_available(), bool)
    True
    """
    try:
        import numba  # noqa: F401
    except ImportError:
        return False
    return True


@dataclass(frozen=True)
class _E:
    """A value of the generated code: its variable and the actuator axes it depends on."""

    code: str
    deps: frozenset[int]

    @property
    def level(self) -> int:
        """The loop it is computed in: 1 + the last axis it depends on."""
        return max(self.deps) + 1


#: A value while the code is written: a generated variable, a float constant or a flag.
Val = Any


def _lit(value: float) -> str:
    return f"({float(value)!r})"


def _code(a: Val) -> str:
    if isinstance(a, _E):
        return a.code
    if isinstance(a, bool):
        return "True" if a else "False"
    return _lit(a)


def _deps(*items: Val) -> frozenset[int]:
    return frozenset().union(*(a.deps for a in items if isinstance(a, _E)))


def _level(*items: Val) -> int:
    return max([a.level for a in items if isinstance(a, _E)] + [0])


class _Writer:
    """Statements per loop level; every value bound to a variable so each is computed once."""

    def __init__(self, k: int):
        self.levels: list[list[str]] = [[] for _ in range(k + 1)]
        self.count = 0
        self.known: dict[str, _E] = {}
        self.values: list[_E] = []
        # values that depend on one later axis alone (the tip of the second crank): computed once per
        # value of that axis before the loops, into a table the loops read
        self.tables: dict[int, list[tuple[str, str, bool]]] = {a: [] for a in range(1, k)}

    def bind(self, code: str, deps: frozenset[int], boolean: bool = False) -> _E:
        if code in self.known:  # the same operation on the same operands: computed once
            return self.known[code]
        value = _E(f"v{self.count}", deps)
        self.count += 1
        (axis,) = deps if len(deps) == 1 else (0,)
        if axis > 0:
            self.tables[axis].append((value.code, code, boolean))
            self.levels[value.level].append(f"{value.code} = t{value.code}[i{axis}]")
        else:
            self.levels[value.level if deps else 0].append(f"{value.code} = {code}")
        self.known[code] = value
        self.values.append(value)
        return value

    def op(self, a: Val, sign: str, b: Val) -> Val:
        """``a sign b`` (+, -, *, /) as numpy computes it; two constants are folded (the same IEEE operation)."""
        if not isinstance(a, _E) and not isinstance(b, _E):
            a, b = float(a), float(b)
            if sign == "/":
                return a / b
            return a + b if sign == "+" else a - b if sign == "-" else a * b
        return self.bind(f"{_code(a)} {sign} {_code(b)}", _deps(a, b))

    def neg(self, a: Val) -> Val:
        return -float(a) if not isinstance(a, _E) else self.bind(f"-{a.code}", a.deps)

    def both(self, a: Val, b: Val) -> Val:
        """``a & b`` for validity flags (True where an operand is the constant True)."""
        if a is True:
            return b
        if b is True:
            return a
        if a is False or b is False:
            return False
        return self.bind(f"{_code(a)} & {_code(b)}", _deps(a, b), True)  # no branch, unlike "and"

    def where(self, cond: Val, yes: Val, no: Val) -> Val:
        if cond is True:
            return yes
        return self.bind(f"{_code(yes)} if {_code(cond)} else {_code(no)}", _deps(cond, yes, no))

    def call(self, function: str, *args: Val) -> Val:
        return self.bind(f"{function}({', '.join(_code(a) for a in args)})", _deps(*args))


class _Trace:
    """The plan run symbolically: :meth:`AssemblyPlan._evaluate` with ``detail=False``, written out."""

    def __init__(self, plan: AssemblyPlan, w: _Writer):
        self.plan, self.w = plan, w
        ground = plan.mechanism.ground
        self.rot: dict[str, Any] = {ground: (1.0, 0.0)}
        self.anchor: dict[str, Any] = {ground: ((0.0, 0.0), (0.0, 0.0))}
        self.valid_rot: dict[str, Any] = {ground: True}
        self.valid_pos: dict[str, Any] = {ground: True}
        self.turn: list[Any] = []
        self.slide: dict[str, Any] = {}
        self.loops: dict[str, Any] = {}
        self.inputs: list[tuple[str, ...]] = []

    def run(self) -> None:
        plan, w = self.plan, self.w
        for axis, d in enumerate(plan.drives):
            on = frozenset([axis])
            if d.kind is JointKind.R:  # cos and sin of the turn from the reference, per axis with numpy
                c = w.bind(f"a{axis}[0, i{axis}]", on)
                s = w.bind(f"a{axis}[1, i{axis}]", on)
                self.turn.append((c, s))
            else:
                self.turn.append(None)
                self.slide[d.name] = w.bind(f"a{axis}[0, i{axis}]", on)
        ground = plan.mechanism.ground
        for step in plan.steps:
            if isinstance(step, Turn):
                c0, s0 = self.rot[step.source]
                c1, s1 = self.turn[step.drive]
                s1 = s1 if step.sign > 0 else w.neg(s1)
                if step.source == ground:
                    self.rot[step.group] = (c1, s1)
                else:
                    self.rot[step.group] = (w.op(w.op(c0, "*", c1), "-", w.op(s0, "*", s1)),
                                            w.op(w.op(s0, "*", c1), "+", w.op(c0, "*", s1)))
                self.valid_rot[step.group] = self.valid_rot[step.source]
            elif isinstance(step, Place):
                self.place(step.via, True)
            else:
                self.close(step)

    def rotation(self, group: str) -> tuple[Val, Val]:
        value = self.rot[group]
        pair: tuple[Val, Val] = value() if callable(value) else value  # a closure's rotation: when first used
        return pair

    def world(self, link: str, xy: tuple[float, float]) -> tuple[Val, Val]:
        body, (ax, ay) = self.anchor[link]
        if xy == body:
            return ax, ay
        c, s = self.rotation(self.plan._group[link])
        x, y = xy[0] - body[0], xy[1] - body[1]
        w = self.w
        return (w.op(w.op(w.op(c, "*", x), "-", w.op(s, "*", y)), "+", ax),
                w.op(w.op(w.op(s, "*", x), "+", w.op(c, "*", y)), "+", ay))

    def place(self, via: Via, ok: Val) -> None:
        plan, w = self.plan, self.w
        link = via.link
        x, y = self.world(via.source, plan._local[(via.source, via.site)])
        if via.slide_sign:
            c, s = self.rotation(plan._group[link])
            assert via.axis is not None  # a placement along a P pair has its axis
            ux, uy = via.axis
            amount = w.op(float(via.slide_sign), "*", self.slide[via.site])
            x = w.op(x, "+", w.op(amount, "*", w.op(w.op(c, "*", ux), "-", w.op(s, "*", uy))))
            y = w.op(y, "+", w.op(amount, "*", w.op(w.op(s, "*", ux), "+", w.op(c, "*", uy))))
        self.anchor[link] = (plan._local[(link, via.site)], (x, y))
        valid = w.both(self.valid_pos[via.source], self.valid_rot[plan._group[link]])
        self.valid_pos[link] = w.both(valid, ok)

    def close(self, step: Close) -> None:
        w = self.w
        if step.relations:
            raise Unsupported(f"{'+'.join(step.loops)}: an actuator relation inside a closure")
        params: dict[str, Any] = {}
        for name, parts in step.offsets:
            x: Any = 0.0
            y: Any = 0.0
            for part in parts:
                if isinstance(part, PlacedPoint):
                    px, py = self.world(part.link, part.xy)
                else:
                    c, s = self.rotation(part.group)
                    vec = part.vector
                    px = w.op(w.op(c, "*", vec[0]), "-", w.op(s, "*", vec[1]))
                    py = w.op(w.op(s, "*", vec[0]), "+", w.op(c, "*", vec[1]))
                x, y = (w.op(x, "+", px), w.op(y, "+", py)) if part.sign > 0 else (w.op(x, "-", px), w.op(y, "-", py))
            params[name] = (x, y)
        for direction in step.directions:
            c, s = self.rotation(direction.group)
            ux, uy = direction.axis
            params[direction.name] = (w.op(w.op(c, "*", ux), "-", w.op(s, "*", uy)),
                                      w.op(w.op(s, "*", ux), "+", w.op(c, "*", uy)))
        upstream: Any = True
        for link in step.depends_links:
            upstream = w.both(upstream, self.valid_pos[link])
        for group in step.depends_groups:
            upstream = w.both(upstream, self.valid_rot[group])
        if step.solver == "dyad-rrr":
            closed, rotations, slides = self._rrr(step, params)
        elif step.solver == "dyad-rrp":
            closed, rotations, slides = self._rrp(step, params)
        else:
            raise Unsupported(f"{'+'.join(step.loops)}: the {step.solver} solver")
        ok = w.both(closed, upstream)
        for group, rotation in zip(step.problem.angles, rotations, strict=True):
            self.rot[group] = rotation
            self.valid_rot[group] = ok
        for joint, value in zip(step.slides, slides, strict=True):
            self.slide[joint] = value
        for via in step.via:
            self.place(via, ok)
        for loop in step.loops:
            self.loops[loop] = ok

    def _offset(self, problem: Any, params: dict[str, Any]) -> tuple[Val, Val]:
        key = problem.cycles[0].offset
        return (0.0, 0.0) if key is None else params[key]

    def _rrr(self, step: Close, params: dict[str, Any]) -> tuple[Val, tuple[Any, ...], tuple[Val, ...]]:
        """:meth:`solvers.dyad.DyadRRR._lean`, operation for operation."""

        w, problem, plan = self.w, step.problem, self.plan
        solver: Any = solver_registry.get_solver("dyad-rrr")  # an analytic solver: it has mode()
        v1, v2 = _segments(problem, 0), _segments(problem, 1)
        l1, l2 = float(np.hypot(*v1)), float(np.hypot(*v2))
        cx, cy = self._offset(problem, params)
        if not isinstance(cx, _E) and not isinstance(cy, _E):
            raise Unsupported(f"{'+'.join(step.loops)}: a closure that no actuator moves")
        sigma, tol = solver.mode(problem, plan.scale), SINGULAR_TOLERANCE * plan.scale
        d2 = w.op(w.op(cx, "*", cx), "+", w.op(cy, "*", cy))
        total, diff = l1 + l2, abs(l1 - l2)
        closed = w.bind(f"{_code(d2)} <= {_lit((total + tol) ** 2)}", _deps(d2), True)
        if diff > tol:
            closed = w.both(closed, w.bind(f"{_code(d2)} >= {_lit((diff - tol) ** 2)}", _deps(d2), True))
        else:
            closed = w.both(closed, w.bind(f"{_code(d2)} > {_lit(tol * tol)}", _deps(d2), True))
        area = w.op(w.op(total * total, "-", d2), "*", w.op(d2, "-", diff * diff))
        area = w.call("max", area, 0.0)
        area = w.call("sqrt", area)
        inv = w.call("max", d2, tol * tol)
        inv = w.op(-0.5, "/", inv)
        across = w.op(area, "*", inv)
        if sigma < 0:
            across = w.neg(across)
        if l1 == l2:
            w1x = w.op(w.op(cx, "*", -0.5), "-", w.op(across, "*", cy))
            w1y = w.op(w.op(cy, "*", -0.5), "+", w.op(across, "*", cx))
        else:
            along = w.op(w.op(l1 * l1 - l2 * l2, "*", inv), "-", 0.5)
            w1x = w.op(w.op(along, "*", cx), "-", w.op(across, "*", cy))
            w1y = w.op(w.op(along, "*", cy), "+", w.op(across, "*", cx))

        # the numpy sweep computes a rotation when it is first used (a Lazy pair): so does the code
        @functools.cache
        def first() -> tuple[Val, Val]:
            a, b = v1[0] / (l1 * l1), v1[1] / (l1 * l1)
            return (w.op(w.op(a, "*", w1x), "+", w.op(b, "*", w1y)), w.op(w.op(a, "*", w1y), "-", w.op(b, "*", w1x)))

        @functools.cache
        def second() -> tuple[Val, Val]:
            a, b = v2[0] / (l2 * l2), v2[1] / (l2 * l2)
            w2x, w2y = w.op(w.neg(cx), "-", w1x), w.op(w.neg(cy), "-", w1y)
            return (w.op(w.op(a, "*", w2x), "+", w.op(b, "*", w2y)), w.op(w.op(a, "*", w2y), "-", w.op(b, "*", w2x)))

        return closed, (first, second), ()

    def _rrp(self, step: Close, params: dict[str, Any]) -> tuple[Val, tuple[Any, ...], tuple[Val, ...]]:
        """:meth:`solvers.dyad.DyadRRP.solve`, operation for operation."""

        w, problem, plan = self.w, step.problem, self.plan
        solver: Any = solver_registry.get_solver("dyad-rrp")
        v = _segments(problem, 0)
        length = float(np.hypot(*v))
        cx, cy = self._offset(problem, params)
        term = _slide_term(problem)
        wx, wy = (w.op(float(term.sign), "*", a) for a in params[term.direction])
        if not any(isinstance(a, _E) for a in (cx, cy, wx, wy)):
            raise Unsupported(f"{'+'.join(step.loops)}: a closure that no actuator moves")
        along = w.op(w.op(cx, "*", wx), "+", w.op(cy, "*", wy))
        off_line = w.call("abs", w.op(w.op(cx, "*", wy), "-", w.op(cy, "*", wx)))
        margin = w.op(length, "-", off_line)
        closed = w.bind(f"{_code(margin)} >= {_lit(-SINGULAR_TOLERANCE * plan.scale)}", _deps(margin), True)
        root = w.call("sqrt", w.op(w.call("max", margin, 0.0), "*", w.op(length, "+", off_line)))
        mode = float(solver.mode(problem, plan.scale))
        s = w.where(closed, w.op(w.neg(along), "+", w.op(mode, "*", root)), 0.0)
        tx = w.op(w.neg(cx), "-", w.op(s, "*", wx))
        ty = w.op(w.neg(cy), "-", w.op(s, "*", wy))
        scale2 = length * length
        cos = w.op(w.op(w.op(v[0], "*", tx), "+", w.op(v[1], "*", ty)), "/", scale2)
        sin = w.op(w.op(w.op(v[0], "*", ty), "-", w.op(v[1], "*", tx)), "/", scale2)
        rotation = (w.where(closed, cos, 1.0), w.where(closed, sin, 0.0))
        return closed, (rotation,), (s,)


def kernel_source(plan: AssemblyPlan) -> str:
    """The Python source of the sweep kernel of ``plan`` (raises :class:`Unsupported`).

    See :func:`_generate`.
    """
    return _generate(plan)[0]


def _generate(plan: AssemblyPlan) -> tuple[str, list[frozenset[int]]]:
    """The kernel's source and the axes each of its values depends on (raises :class:`Unsupported`).

    ``kernel(a0, ..., counts, bounds)`` takes per actuator an array ``(2, n)``
    (cosine and sine of the turn from the reference for an R actuator) or
    ``(1, n)`` (the slide of a P one); it adds the reachable count and each
    loop's to ``counts`` (int64, loops + 1) and widens ``bounds`` (float,
    sites x 4: xmin, ymin, xmax, ymax) over the reachable samples.
    """

    k = len(plan.drives)
    w = _Writer(k)
    trace = _Trace(plan, w)
    trace.run()
    ok_loops = []
    for loop in plan.loops:
        if loop.id not in trace.loops:
            raise Unsupported(f"{loop.id}: a loop completed by placements alone")
        ok_loops.append(trace.loops[loop.id])
    every: Any = True
    for ok in ok_loops:
        every = w.both(every, ok)
    sites = []
    for name, link, xy, alias in plan_sites(plan):
        if alias is None:
            x, y = trace.world(link, xy)
            sites.append((name, x, y))
    names = [name for name, _, _ in sites]
    index = {name: i for i, name in enumerate(names)}
    top = _level(every)
    pad = "    "

    def mult(level: int) -> str:
        """Samples below one iteration at ``level``: the product of the later axes' sizes."""
        return " * ".join([f"n{a}" for a in range(level, k)]) or "1"

    def single_axis(x: Val, y: Val) -> int:
        """The axis a site depends on alone (a table value), else 0."""
        deps = _deps(x, y)
        return next(iter(deps)) if len(deps) == 1 and next(iter(deps)) > 0 else 0

    def widen(i: int, x: str, y: str, level: int, depth: int) -> list[str]:
        # the numpy sweep adds 0.0 (an unselected sample's offset) to array positions: -0.0 becomes 0.0
        xs, ys = (x, y) if level == 0 else (f"{x} + 0.0", f"{y} + 0.0")
        return [f"{pad * depth}b{i}_{j} = {pick}(b{i}_{j}, {value})"
                for j, (value, pick) in enumerate(((xs, "min"), (ys, "min"), (xs, "max"), (ys, "max")))]

    def bounds_update(level: int, depth: int) -> list[str]:
        lines = []
        for name, x, y in sites:
            if _level(x, y) != level:
                continue
            axis = single_axis(x, y)
            if axis:  # marked now, widened once per value of its axis after the loops
                lines.append(f"{pad * depth}hit{axis}[i{axis}] = True")
            else:
                lines += widen(index[name], _code(x), _code(y), level, depth)
        return list(dict.fromkeys(lines))

    def table_bounds() -> list[str]:
        lines = []
        for axis in range(1, k):
            on = [(name, x, y) for name, x, y in sites if single_axis(x, y) == axis]
            if not on:
                continue
            lines += [f"{pad}for i{axis} in range(n{axis}):", f"{pad * 2}if hit{axis}[i{axis}]:"]
            for name, x, y in on:
                xs, ys = (f"t{v.code}[i{axis}]" if isinstance(v, _E) else _code(v) for v in (x, y))
                lines += widen(index[name], xs, ys, axis + 1, 3)
        return lines

    head = [f"def kernel({', '.join(f'a{a}' for a in range(k))}, counts, bounds):"]
    head += [f"{pad}n{a} = a{a}.shape[1]" for a in range(k)]
    head += [f"{pad}c{j} = 0" for j in range(len(ok_loops) + 1)]
    head += [f"{pad}hit{a} = np.zeros(n{a}, np.bool_)" for a in range(1, k)]
    for name in names:
        i = index[name]
        head += [f"{pad}b{i}_{j} = bounds[{i}, {j}]" for j in range(4)]
    body: list[str] = []

    def emit(level: int, depth: int) -> None:
        ind = pad * depth
        body.extend(ind + line for line in w.levels[level])
        if level == 0:
            for axis, table in w.tables.items():
                if not table:
                    continue
                body.extend(f"{ind}t{name} = np.empty(n{axis}, np.{'bool_' if flag else 'float64'})"
                            for name, _, flag in table)
                body.append(f"{ind}for i{axis} in range(n{axis}):")
                for name, code, _ in table:
                    body.extend([f"{ind}{pad}{name} = {code}", f"{ind}{pad}t{name}[i{axis}] = {name}"])
        for j, ok in enumerate(ok_loops):
            if _level(ok) == level:
                body.extend([f"{ind}if {_code(ok)}:", f"{ind}{pad}c{j + 1} += {mult(level)}"])
        if level == top:
            body.extend([f"{ind}if {_code(every)}:", f"{ind}{pad}c0 += {mult(level)}"])
        if level >= top:
            body.append(f"{ind}any{level} = {_code(every)}")
        else:
            body.append(f"{ind}any{level} = False")
        if level < k:
            body.append(f"{ind}for i{level} in range(n{level}):")
            emit(level + 1, depth + 1)
            if level < top:
                body.extend([f"{ind}{pad}if any{level + 1}:", f"{ind}{pad * 2}any{level} = True"])
        body.append(f"{ind}if any{level}:")
        body.extend(bounds_update(level, depth + 1) or [f"{ind}{pad}pass"])

    emit(0, 1)
    tail = table_bounds() + [f"{pad}counts[{j}] += c{j}" for j in range(len(ok_loops) + 1)]
    for name in names:
        i = index[name]
        tail += [f"{pad}bounds[{i}, {j}] = b{i}_{j}" for j in range(4)]
    preamble = [f'"""The sweep kernel of {plan.mechanism.name}, generated by topo.kinematics.sweepkernel."""', "",
                "from math import sqrt", "", "import numpy as np", "", ""]
    return "\n".join(preamble + head + body + tail) + "\n", [v.deps for v in w.values]


#: Cost of one element of a numpy array operation against one scalar operation
#: of the compiled kernel (measured here on the five-bar: 6.6 against 43 M poses/s
#: for the same arithmetic), and of one boolean mask element per loop.
_NUMPY_ELEMENT, _MASK_ELEMENT = 6.0, 1.0


def work(plan: AssemblyPlan, sizes: list[int]) -> tuple[float, float]:
    """Estimated operations of the compiled kernel and of the numpy sweep on a grid of ``sizes``.

    The kernel computes each value once per iteration of the loop it sits in
    (the product of the sizes of the axes up to its last one); the numpy
    sweep once per element of its own sub-grid (the axes it depends on), at
    :data:`_NUMPY_ELEMENT` times the cost, plus boolean masks over the whole
    grid. ``--kernel auto`` takes the kernel where its estimate is lower.

    >>> from topo.analysis import assembly_plan
    >>> from topo.loader import load
    >>> compiled, numpy = work(assembly_plan(load("five-bar")), [2000, 2000])
    >>> compiled < numpy
    True
    """
    _, deps = _generate(plan)
    prefix = [math.prod(sizes[:level]) for level in range(len(sizes) + 1)]
    compiled = float(sum(prefix[max(d) + 1] if d else 1 for d in deps))
    numpy = _NUMPY_ELEMENT * sum(math.prod(sizes[a] for a in d) for d in deps)
    numpy += _MASK_ELEMENT * prefix[-1] * (len(plan.loops) + 3)
    return compiled, numpy


class CompiledSweep:
    """The compiled kernel of one plan: :meth:`run` sweeps a grid (counts and bounds).

    The kernel is compiled by numba on first use, or loaded from the user's
    cache (:mod:`topo.cache`): the generated module and numba's machine code
    beside it, keyed by the hash of the source (so by the plan's structure and
    dimensions). A cache entry is executed only if its text is the source
    generated here, and only from a directory that only this user can write;
    anything else is compiled afresh in memory.
    """

    def __init__(self, plan: AssemblyPlan):

        self.plan = plan
        self.source = kernel_source(plan)
        if not numba_available():
            raise Unsupported("numba is not installed (pip install topo-linkage[fast])")
        sites = plan_sites(plan)
        self.kernel = _load_kernel(self.source, plan.mechanism.name,
                                   (len(plan.drives), len(plan.loops) + 1, sum(a is None for *_, a in sites)))
        self.names = [name for name, _, _, alias in sites if alias is None]
        self.aliases = {name: alias for name, _, _, alias in sites if alias is not None}
        self.order = [name for name, _, _, _ in sites]

    def axes(self, values: list[np.ndarray]) -> list[np.ndarray]:
        """The per-axis inputs of the kernel: the turn's cosine and sine (as the numpy sweep computes them)."""
        out = []
        for d, v in zip(self.plan.drives, values, strict=True):
            if d.kind is JointKind.R:
                delta = np.radians(v - d.reference)
                out.append(np.ascontiguousarray(np.stack([np.cos(delta), np.sin(delta)])))
            else:
                out.append(np.ascontiguousarray(np.asarray(v, float)[None, :]))
        return out

    def run(self, values: list[np.ndarray], progress: Callable[[int], None] | None = None,
            block: int = 1 << 22) -> tuple[int, dict[str, int], dict[str, list[float] | None]]:
        """``(reachable, {loop: count}, {name: [xmin, ymin, xmax, ymax] or None})`` over the grid ``values``.

        The first axis is cut into blocks of about ``block`` samples, after
        each of which ``progress`` (if given) is called with their number.
        """
        axes = self.axes(values)
        if not axes:
            raise Unsupported("a mechanism without actuators")
        counts = np.zeros(len(self.plan.loops) + 1, np.int64)
        bounds = np.empty((len(self.names), 4))
        bounds[:, :2], bounds[:, 2:] = np.inf, -np.inf
        trailing = math.prod(a.shape[1] for a in axes[1:])
        step = max(1, block // max(trailing, 1))
        for start in range(0, axes[0].shape[1], step):
            part = [np.ascontiguousarray(axes[0][:, start:start + step]), *axes[1:]]
            self.kernel(*part, counts, bounds)
            if progress is not None:
                progress(part[0].shape[1] * trailing)
        reachable = int(counts[0])
        loops = {loop.id: int(c) for loop, c in zip(self.plan.loops, counts[1:], strict=True)}
        table = {name: (None if not reachable else [float(v) for v in row])
                 for name, row in zip(self.names, bounds, strict=True)}
        table.update({name: table[alias] for name, alias in self.aliases.items()})
        return reachable, loops, {name: table[name] for name in self.order}


def _load_kernel(source: str, label: str, shape: tuple[int, int, int]) -> Any:
    """The numba-compiled ``kernel`` of ``source``: from the user's cache where it is safe, else compiled now.

    A damaged entry (its text, or numba's files beside it) is removed and
    written afresh once; should that fail too, the kernel is compiled in memory.
    """
    import hashlib

    import numba


    options: dict[str, Any] = {"fastmath": False, "nogil": True, "error_model": "numpy"}
    digest = hashlib.sha256(source.encode()).hexdigest()[:32]
    folder = cache.folder("kernels")
    if folder is not None:
        path = folder / f"sweep_{digest}.py"
        for _ in range(2):
            try:
                function = numba.njit(cache=True, **options)(_cached_module(path, source, digest).kernel)
                _warm_up(function, shape)
                return function
            except Exception:  # a damaged entry: remove it with numba's files, and write it afresh
                cache.discard(path)
                for stale in (folder / "__pycache__").glob(f"sweep_{digest}.*"):
                    cache.discard(stale)
    namespace: dict[str, Any] = {}
    exec(compile(source, f"<topo sweep kernel of {label}>", "exec"), namespace)
    return numba.njit(**options)(namespace["kernel"])


def _cached_module(path: Path, source: str, digest: str) -> Any:
    """The module of the cache entry ``path``, (re)written first unless its text is exactly ``source``.

    The module runs ``source`` itself, never what the file holds; the file is
    there for numba, which keys its machine code beside it on the file.
    """
    import types


    if not path.is_file() or path.read_text(encoding="utf-8") != source:  # missing, or not what topo wrote
        cache.write_atomically(path, source)
    name = f"topo_sweep_{digest}"
    module = sys.modules.get(name)
    if module is None:
        module = types.ModuleType(name)
        module.__file__ = str(path)
        exec(compile(source, str(path), "exec"), module.__dict__)
        sys.modules[name] = module  # numba finds the module of a cached kernel by its name
    return module


def _warm_up(function: Any, shape: tuple[int, int, int]) -> None:
    """Compile (or load) ``function`` now, on one sample, so a damaged cache entry shows here.

    ``shape`` is (actuators, counts, sites).
    """
    k, counts, sites = shape
    function(*[np.ones((2, 1)) for _ in range(k)], np.zeros(counts, np.int64), np.zeros((sites, 4)))


@functools.lru_cache(maxsize=32)
def _compiled(plan: AssemblyPlan) -> CompiledSweep:
    return CompiledSweep(plan)


def compile_sweep(plan: AssemblyPlan, kernel: str = "auto", sizes: list[int] | None = None) -> CompiledSweep | None:
    """The compiled kernel for ``plan`` per the ``--kernel`` choice, or None for the numpy sweep.

    ``"numpy"``: None. ``"numba"``: the kernel, or :class:`~topo.errors.UsageError`
    saying why there is none. ``"auto"``: the kernel where numba is installed,
    the plan is covered and (given the grid ``sizes``) :func:`work` estimates
    it faster, else None.
    """
    if kernel not in KERNELS:
        raise UsageError(f"--kernel: unknown kernel {kernel!r} (choose from {', '.join(KERNELS)})")
    if kernel == "numpy":
        return None
    try:
        if kernel == "auto":
            if not numba_available():
                return None
            if sizes is not None:
                compiled, numpy = work(plan, sizes)
                if compiled >= numpy:
                    return None
        return _compiled(plan)
    except Unsupported as exc:
        if kernel == "numba":
            raise UsageError(f"--kernel numba cannot sweep {plan.mechanism.name}: {exc}; "
                             "use --kernel numpy or auto") from None
        return None
