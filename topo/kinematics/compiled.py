"""A small assembly plan compiled to straight-line Python (one pose on floats).

:func:`compile_plan` writes the steps of an
:class:`~topo.kinematics.assembly.AssemblyPlan` out as the source of one
Python function: every rotation, anchor and validity flag is a local
variable, every body-frame constant a literal, and each closure a call of
its solver's scalar form (:meth:`solvers.dyad.DyadRRR.scalar`; a solver
without one is called with float parameters). The expressions are those of
the batch path, operation for operation, so the results agree with it to
the last digit or so (the tests compare them on every bundled mechanism).
Compiling costs about 60 µs a line, so :mod:`topo.kinematics.onepose` uses
it for plans of up to :data:`MAX_STEPS` steps and runs larger ones step by
step.

Examples
--------
>>> from topo.analysis import assembly_plan
>>> from topo.loader import load
>>> program = compile_plan(assembly_plan(load("five-bar")))
>>> reachable, loops, state = program.run(150.0, 84.974928)
>>> reachable, loops[0][0], [round(v, 6) for v in program.details(state)[0][4:6]]   # status of L1, joint C
(True, 0, [1.192885, 1.666897])
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

import solvers as solver_registry
from solvers.base import Status
from solvers.dyad import ScalarResult, ScalarSolve
from topo.kinematics.solution import RESIDUAL_TOLERANCE
from topo.kinematics.steps import Close, Place, PlacedPoint, Turn, Via
from topo.model import JointKind

if TYPE_CHECKING:
    from topo.kinematics.assembly import AssemblyPlan
    from topo.loops import Loop

__all__ = ["compile_plan", "Program", "MAX_STEPS", "batch_closure"]

#: Plans with more steps run step by step (compiling grows with the plan's size).
MAX_STEPS = 64

XY = tuple[float, float]

#: Joints and points as flat ``(x0, y0, x1, y1, ...)``, and every link's ``(cos, sin)``.
Positions = tuple[tuple[float, ...], tuple[float, ...], tuple[XY, ...]]


@dataclass(frozen=True)
class Program:
    """A compiled plan.

    Attributes
    ----------
    run : callable
        ``run(*values) -> (reachable, loops, state)``: whether every loop
        closed, per loop of the plan (in its order) ``(status, gap,
        margin)``, and the state ``details`` reads.
    details : callable
        ``details(state) -> (joints, points, rotations)``: the world
        positions of every pin and point (mechanism order, flat: ``x0, y0,
        x1, ...``) and the ``(cos, sin)`` of every link.
    residuals : callable
        ``residuals(state)``: each loop's largest joint mismatch.
    source : str
        The generated code.
    """

    run: Callable[..., tuple[bool, tuple[tuple[int, float, float], ...], tuple[float, ...]]]
    details: Callable[[tuple[float, ...]], Positions]
    residuals: Callable[[tuple[float, ...]], tuple[float, ...]]
    source: str


def _literal(value: float) -> str:
    return f"({float(value)!r})"


class _Writer:
    """Emits the code: names every group, link and slide by an index."""

    def __init__(self, plan: AssemblyPlan):
        self.plan = plan
        m = plan.mechanism
        self.local = plan._local
        self.group_of: Mapping[str, str] = plan._group
        self.groups = {m.ground: 0}
        self.links = {m.ground: 0}
        self.slides: dict[str, int] = {}
        self.body: dict[str, XY] = {m.ground: (0.0, 0.0)}
        for step in plan.steps:
            vias = (step.via,) if isinstance(step, Place) else step.via if isinstance(step, Close) else ()
            for via in vias:
                self.body[via.link] = self.local[(via.link, via.site)]
        self.lines: list[str] = []
        self.namespace: dict[str, Any] = {"radians": math.radians, "cos": math.cos, "sin": math.sin,
                                          "sqrt": math.sqrt}
        self.temp = 0

    def emit(self, line: str) -> None:
        self.lines.append("    " + line)

    def rot(self, group: str) -> tuple[str, str]:
        i = self.groups.setdefault(group, len(self.groups))
        return f"c{i}", f"s{i}"

    def link(self, name: str) -> int:
        return self.links.setdefault(name, len(self.links))

    def slide(self, name: str) -> str:
        return f"q{self.slides.setdefault(name, len(self.slides))}"

    def world(self, link: str, xy: XY) -> tuple[str, str]:
        """Expressions of the world position of body point ``xy`` of ``link`` (as ``_world``)."""
        i = self.link(link)
        body = self.body[link]
        if tuple(xy) == body:
            return f"x{i}", f"y{i}"
        c, s = self.rot(self.group_of[link])
        px, py = _literal(xy[0] - body[0]), _literal(xy[1] - body[1])
        return f"({c} * {px} - {s} * {py} + x{i})", f"({s} * {px} + {c} * {py} + y{i})"

    # -- steps -----------------------------------------------------------------
    def turn(self, step: Turn) -> None:
        c, s = self.rot(step.group)
        c1, s1 = f"tc{step.drive}", f"ts{step.drive}" if step.sign > 0 else f"(-ts{step.drive})"
        if step.source == self.plan.mechanism.ground:
            self.emit(f"{c} = {c1}; {s} = {s1}")
        else:
            c0, s0 = self.rot(step.source)
            self.emit(f"{c} = {c0} * {c1} - {s0} * {s1}; {s} = {s0} * {c1} + {c0} * {s1}")
        self.emit(f"v{c} = v{self.rot(step.source)[0]}")

    def place(self, via: Via, ok: str | None = None) -> None:
        link, source = self.link(via.link), via.source
        x, y = self.world(source, self.local[(source, via.site)])
        c, s = self.rot(self.group_of[via.link])
        if via.slide_sign:
            assert via.axis is not None  # a placement along a P pair has its axis
            ux, uy = _literal(via.axis[0]), _literal(via.axis[1])
            self.emit(f"_a = {via.slide_sign} * {self.slide(via.site)}")
            self.emit(f"x{link} = {x} + _a * ({c} * {ux} - {s} * {uy}); "
                      f"y{link} = {y} + _a * ({s} * {ux} + {c} * {uy})")
        else:
            self.emit(f"x{link} = {x}; y{link} = {y}")
        valid = f"vp{self.link(source)} and v{c}"
        self.emit(f"vp{link} = {valid}" + (f" and {ok}" if ok else ""))

    def close(self, step: Close, number: int) -> None:
        params: list[str] = []
        for name, parts in step.offsets:
            self.emit("_x = 0.0; _y = 0.0")
            for part in parts:
                if isinstance(part, PlacedPoint):
                    px, py = self.world(part.link, part.xy)
                else:
                    c, s = self.rot(part.group)
                    vx, vy = _literal(part.vector[0]), _literal(part.vector[1])
                    px, py = f"({c} * {vx} - {s} * {vy})", f"({s} * {vx} + {c} * {vy})"
                op = "+" if part.sign > 0 else "-"
                self.emit(f"_x = _x {op} {px}; _y = _y {op} {py}")
            self.emit(f"o{len(params)} = (_x, _y)")
            params.append(f"{name!r}: o{len(params)}")
        for direction in step.directions:
            c, s = self.rot(direction.group)
            ux, uy = _literal(direction.axis[0]), _literal(direction.axis[1])
            params.append(f"{direction.name!r}: ({c} * {ux} - {s} * {uy}, {s} * {ux} + {c} * {uy})")
        for value in step.relations:
            known = f"d{value.drive}" if value.kind == "angle" else f"v{value.drive}"
            params.append(f"{value.name!r}: {value.sign} * {known}")
        upstream = [f"vp{self.link(link)}" for link in step.depends_links]
        upstream += [f"v{self.rot(group)[0]}" for group in step.depends_groups]
        solver = solver_registry.get_solver(step.solver)
        make = getattr(solver, "scalar", None)
        scale = self.plan.scale
        self.namespace[f"close{number}"] = (make(step.problem, scale) if make is not None
                                            else batch_closure(solver, step.problem, scale))
        self.emit(f"_u = {' and '.join(upstream) or 'True'}")
        self.emit(f"_r, _q, _st, _gap, _mg = close{number}({{{', '.join(params)}}})")
        self.emit("_ok = _st == 0 and _u")
        for group, rotation in zip(step.problem.angles, range(len(step.problem.angles)), strict=True):
            c, s = self.rot(group)
            self.emit(f"{c}, {s} = _r[{rotation}]; v{c} = _ok")
        for k, joint in enumerate(step.slides):
            self.emit(f"{self.slide(joint)} = _q[{k}]")
        for via in step.via:
            self.place(via, "_ok")
        for loop in step.loops:
            self.emit(f"loop_{self.loop_index[loop]} = (_st if _u else {int(Status.UPSTREAM)}, _gap, _mg)")

    def residual(self, loop: Loop) -> str:
        """Expression of a loop's largest joint mismatch (as ``_loop_residual``)."""
        misses = []
        k = len(loop.links)
        for i, pin in enumerate(loop.joints):
            a, b = loop.links[i], loop.links[(i + 1) % k]
            ax, ay = self.world(a, self.local[(a, pin)])
            bx, by = self.world(b, self.local[(b, pin)])
            dx, dy = f"({bx} - {ax})", f"({by} - {ay})"
            joint = self.joint_of[pin]
            if joint.kind is JointKind.P:
                assert joint.axis is not None  # every P pair has one (the loader checks)
                c, s = self.rot(self.group_of[joint.links[0]])
                ux, uy = _literal(joint.axis[0]), _literal(joint.axis[1])
                wx, wy = f"({c} * {ux} - {s} * {uy})", f"({s} * {ux} + {c} * {uy})"
                misses.append(f"abs({dx} * {wy} - {dy} * {wx})")
            else:
                misses.append(f"sqrt({dx} * {dx} + {dy} * {dy})")
        return f"max(0.0, {', '.join(misses)})"

    # -- the whole program -------------------------------------------------------
    def write(self) -> Program:
        plan, m = self.plan, self.plan.mechanism
        self.joint_of = {j.pin: j for j in m.joints}
        self.loop_index = {loop.id: i for i, loop in enumerate(plan.loops)}
        count = len(plan.drives)
        self.emit("c0 = 1.0; s0 = 0.0; vc0 = True; x0 = 0.0; y0 = 0.0; vp0 = True")
        for i, d in enumerate(plan.drives):
            if d.kind is JointKind.R:
                self.emit(f"d{i} = radians(v{i} - {_literal(d.reference)}); tc{i} = cos(d{i}); ts{i} = sin(d{i})")
            else:
                self.emit(f"{self.slide(d.name)} = v{i}")
        for number, step in enumerate(plan.steps):
            if isinstance(step, Turn):
                self.turn(step)
            elif isinstance(step, Place):
                self.place(step.via)
            else:
                self.close(step, number)
        closed_by_steps = {loop for s in plan.steps if isinstance(s, Close) for loop in s.loops}
        tolerance = _literal(RESIDUAL_TOLERANCE * plan.scale)
        for loop in plan.loops:
            if loop.id not in closed_by_steps:  # completed by placements alone: closed if its joints meet
                i = self.loop_index[loop.id]
                self.emit(f"_res = {self.residual(loop)}")
                open_ = f"({int(Status.UNREACHABLE)}, _res, 0.0)"
                self.emit(f"loop_{i} = (0, 0.0, 0.0) if _res <= {tolerance} else {open_}")
        names = [f"c{i}, s{i}" for i in range(len(self.groups))] + [f"x{i}, y{i}" for i in range(len(self.links))]
        state = ", ".join(names)
        loops = ", ".join(f"loop_{i}" for i in range(len(plan.loops)))
        reachable = " and ".join(f"loop_{i}[0] == 0" for i in range(len(plan.loops))) or "True"
        self.emit(f"return {reachable}, ({loops}{',' if len(plan.loops) == 1 else ''}), ({state},)")
        run = [f"def run({', '.join(f'v{i}' for i in range(count))}):"] + self.lines
        # positions and residuals, from the state run returns
        self.lines = []
        self.emit(f"({state},) = state")
        joints: list[str] = []
        for pin in m.pins:
            link = plan._first_link[pin]
            joints += self.world(link, self.local[(link, pin)])
        points = [xy for p in m.points for xy in self.world(p.link, self.local[(p.link, p.name)])]
        rotations = ["({}, {})".format(*self.rot(self.group_of[link.name])) for link in m.links]

        def tup(items: list[str]) -> str:
            return f"({', '.join(items)}{',' if len(items) == 1 else ''})"
        self.emit(f"return {tup(joints)}, {tup(points)}, {tup(rotations)}")
        details = ["def details(state):"] + self.lines
        self.lines = []
        self.emit(f"({state},) = state")
        self.emit(f"return {tup([self.residual(loop) for loop in plan.loops])}")
        residuals = ["def residuals(state):"] + self.lines
        source = "\n".join(run + details + residuals) + "\n"
        exec(compile(source, f"<plan of {m.name}>", "exec"), self.namespace)
        return Program(self.namespace["run"], self.namespace["details"], self.namespace["residuals"], source)


def compile_plan(plan: AssemblyPlan) -> Program:
    """The plan's steps as one generated Python function (see the module's description)."""
    return _Writer(plan).write()


def batch_closure(solver: Any, problem: Any, scale: float) -> ScalarSolve:
    """A solver without a scalar form, called with float parameters (one sample)."""
    def solve(params: Mapping[str, Any]) -> ScalarResult:
        result = solver.solve(problem, params, scale=scale, path=False, detail=True)
        rotations = tuple((_float(c), _float(s)) for c, s in result.rotations)
        return (rotations, tuple(_float(v) for v in result.slides), int(_float(result.status)),
                _float(result.gap), _float(result.margin))
    return solve


def _float(value: Any) -> float:
    return float(np.asarray(value, dtype=float).reshape(-1)[0])
