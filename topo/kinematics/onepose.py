"""One pose on Python floats: an assembly plan's steps run without numpy.

Solving a single pose through numpy spends nearly all its time in numpy's
per-call overhead (0-d arrays, broadcasting, masking) rather than in the
arithmetic. :class:`Solver` runs the same steps on floats: a small plan
compiled to straight-line code (:mod:`topo.kinematics.compiled`), a large
one by :class:`OnePose`, where every step of the plan becomes a closure
whose constants (body-frame segments, rotation groups, the pin a link was
placed through) are looked up once. Either way the closed-form solvers
close loops with their scalar forms
(:meth:`solvers.dyad.DyadRRR.scalar` and the others), and any other solver
(Newton, a plug-in) is called with float parameters. The arithmetic is that
of the batch path operation by operation, so the results agree with it to
the last digits (the tests compare them on every bundled mechanism).

The :class:`~topo.kinematics.solution.Solution` it returns is deferred:
each field becomes its one-row array when first read, so a caller that
reads one joint does not pay for the rest.

Examples
--------
>>> from topo.analysis import assembly_plan
>>> from topo.loader import load
>>> plan = assembly_plan(load("five-bar"))
>>> pose = Solver(plan).solve([150.0, 84.974928])
>>> pose.reachable, [round(v, 6) for v in pose.joint("C")]
(True, [1.192885, 1.666897])
>>> pose.solution().joints["C"].shape
(1, 2)
>>> reachable, loops, state = OnePose(plan).run(150.0, 84.974928)   # step by step: the same pose
>>> reachable, [round(v, 6) for v in OnePose(plan).details(state)[0][4:6]]
(True, [1.192885, 1.666897])
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from typing import TYPE_CHECKING, Any

import numpy as np

import solvers as solver_registry
from solvers.base import Status
from topo.kinematics.compiled import MAX_STEPS, Positions, Program, batch_closure, compile_plan
from topo.kinematics.solution import RESIDUAL_TOLERANCE, Solution
from topo.kinematics.steps import Close, Place, PlacedPoint, Turn, Via
from topo.model import JointKind

if TYPE_CHECKING:
    from topo.kinematics.assembly import AssemblyPlan
    from topo.loops import Loop

__all__ = ["Solver", "OnePose", "Pose"]

_CLOSED, _UPSTREAM, _UNREACHABLE = int(Status.CLOSED), int(Status.UPSTREAM), int(Status.UNREACHABLE)
_OTHER_BRANCH = int(Status.OTHER_BRANCH)

XY = tuple[float, float]


class _State:
    """Rotations (per group), anchors (per link), validity and loop results of one pose."""

    __slots__ = ("rot", "at", "vrot", "vpos", "values", "turn", "slide", "loops")

    def __init__(self, ground: str, values: list[float]):
        self.rot: dict[str, XY] = {ground: (1.0, 0.0)}
        self.at: dict[str, XY] = {ground: (0.0, 0.0)}
        self.vrot: dict[str, bool] = {ground: True}
        self.vpos: dict[str, bool] = {ground: True}
        self.values = values
        self.turn: list[tuple[float, float, float] | None] = []
        self.slide: dict[str, float] = {}
        self.loops: dict[str, tuple[int, float, float]] = {}


Op = Callable[[_State], None]
PointOf = Callable[[_State], XY]


class OnePose:
    """The steps of ``plan`` as closures over floats (built once per plan).

    Parameters
    ----------
    plan : AssemblyPlan
    """

    def __init__(self, plan: AssemblyPlan):
        self.plan = plan
        m = plan.mechanism
        self.ground = m.ground
        self.group: Mapping[str, str] = plan._group
        self.local = plan._local
        # a link's anchor is the body point it was placed through (fixed by the plan)
        self.body: dict[str, XY] = {m.ground: (0.0, 0.0)}
        for step in plan.steps:
            vias = (step.via,) if isinstance(step, Place) else step.via if isinstance(step, Close) else ()
            for via in vias:
                self.body[via.link] = self.local[(via.link, via.site)]
        self.drive_kinds = tuple(d.kind for d in plan.drives)
        self.references = tuple(d.reference for d in plan.drives)
        self.ops: list[Op] = [self._compile(step) for step in plan.steps]
        tolerance = plan.scale * RESIDUAL_TOLERANCE
        self.loop_residual = {loop.id: self._residual(loop) for loop in plan.loops}
        self.tolerance = tolerance
        self.joint_points = {pin: self.point(plan._first_link[pin], self.local[(plan._first_link[pin], pin)])
                             for pin in m.pins}
        self.point_points = {p.name: self.point(p.link, self.local[(p.link, p.name)]) for p in m.points}

    # -- compiling -------------------------------------------------------------
    def point(self, link: str, xy: XY) -> PointOf:
        """World position of body point ``xy`` of ``link`` (as the batch path's ``_world``)."""
        body = self.body.get(link)
        if body is None:  # never placed (the plan fails first); the batch path would fail the same way
            raise KeyError(link)
        if xy == body:
            return lambda st: st.at[link]
        group = self.group[link]
        px, py = xy[0] - body[0], xy[1] - body[1]

        def world(st: _State) -> XY:
            c, s = st.rot[group]
            ax, ay = st.at[link]
            return c * px - s * py + ax, s * px + c * py + ay
        return world

    def _compile(self, step: Any) -> Op:
        if isinstance(step, Turn):
            return self._turn(step)
        if isinstance(step, Place):
            return self._place(step.via)
        return self._close(step)

    def _turn(self, step: Turn) -> Op:
        group, source, drive, sign = step.group, step.source, step.drive, step.sign
        from_ground = source == self.ground

        def turn(st: _State) -> None:
            c1, s1, _ = st.turn[drive]  # type: ignore[misc]
            s1 = s1 if sign > 0 else -s1
            if from_ground:
                st.rot[group] = (c1, s1)
            else:
                c0, s0 = st.rot[source]
                st.rot[group] = (c0 * c1 - s0 * s1, s0 * c1 + c0 * s1)
            st.vrot[group] = st.vrot[source]
        return turn

    def _place(self, via: Via) -> Op:
        """Place ``via.link`` from its placed neighbour (a closure then marks it invalid where it failed)."""
        link, site, source = via.link, via.site, via.source
        source_xy = self.point(source, self.local[(source, site)])
        group = self.group[link]
        sign = via.slide_sign
        ux, uy = via.axis if via.axis is not None else (0.0, 0.0)

        def place(st: _State) -> None:
            x, y = source_xy(st)
            if sign:
                c, s = st.rot[group]
                amount = sign * st.slide[site]
                x, y = x + amount * (c * ux - s * uy), y + amount * (s * ux + c * uy)
            st.at[link] = (x, y)
            st.vpos[link] = st.vpos[source] and st.vrot[group]
        return place

    def _close(self, step: Close) -> Op:
        offsets = []
        for name, parts in step.offsets:
            terms: list[tuple[int, PointOf | None, str, XY]] = []
            for part in parts:
                if isinstance(part, PlacedPoint):
                    terms.append((part.sign, self.point(part.link, part.xy), "", (0.0, 0.0)))
                else:
                    terms.append((part.sign, None, part.group, part.vector))
            offsets.append((name, tuple(terms)))
        directions = tuple((d.name, d.group, d.axis) for d in step.directions)
        relations = tuple((v.name, v.drive, v.sign, v.kind == "angle") for v in step.relations)
        links, groups = step.depends_links, step.depends_groups
        solver = solver_registry.get_solver(step.solver)
        problem, scale = step.problem, self.plan.scale
        make = getattr(solver, "scalar", None)
        closure = make(problem, scale) if make is not None else batch_closure(solver, problem, scale)
        angles, slides, loops = problem.angles, step.slides, step.loops
        places = [self._place(via) for via in step.via]
        placed = tuple(zip(places, (via.link for via in step.via), strict=True))

        def close(st: _State) -> None:
            params: dict[str, Any] = {}
            for name, terms in offsets:
                x = y = 0.0
                for sign, where, group, vec in terms:
                    if where is not None:
                        px, py = where(st)
                    else:
                        c, s = st.rot[group]
                        px, py = c * vec[0] - s * vec[1], s * vec[0] + c * vec[1]
                    x, y = (x + px, y + py) if sign > 0 else (x - px, y - py)
                params[name] = (x, y)
            for name, group, (ux, uy) in directions:
                c, s = st.rot[group]
                params[name] = (c * ux - s * uy, s * ux + c * uy)
            for name, drive, sign, is_angle in relations:
                params[name] = sign * (st.turn[drive][2] if is_angle else st.values[drive])  # type: ignore[index]
            upstream = all(st.vpos[link] for link in links) and all(st.vrot[g] for g in groups)
            rotations, values, status, gap, margin = closure(params)
            ok = status == _CLOSED and upstream
            for group, rotation in zip(angles, rotations, strict=True):
                st.rot[group] = rotation
                st.vrot[group] = ok
            for joint, value in zip(slides, values, strict=True):
                st.slide[joint] = value
            for place, link in placed:
                place(st)
                st.vpos[link] = st.vpos[link] and ok
            result = (status if upstream else _UPSTREAM, gap, margin)
            for loop in loops:
                st.loops[loop] = result
        return close

    def _residual(self, loop: Loop) -> Callable[[_State], float]:
        """Largest joint mismatch around ``loop`` (as the batch path's ``_loop_residual``)."""
        kind = self.plan._joint_of
        k = len(loop.links)
        parts = []
        for i, pin in enumerate(loop.joints):
            a, b = loop.links[i], loop.links[(i + 1) % k]
            joint = kind[pin]
            axis = None
            if joint.kind is JointKind.P:
                assert joint.axis is not None  # every P pair has one (the loader checks)
                axis = (self.group[joint.links[0]], joint.axis)
            parts.append((self.point(a, self.local[(a, pin)]), self.point(b, self.local[(b, pin)]), axis))

        def residual(st: _State) -> float:
            worst = 0.0
            for at_a, at_b, axis in parts:
                ax, ay = at_a(st)
                bx, by = at_b(st)
                dx, dy = bx - ax, by - ay
                if axis is not None:
                    c, s = st.rot[axis[0]]
                    ux, uy = axis[1]
                    wx, wy = c * ux - s * uy, s * ux + c * uy
                    miss = abs(dx * wy - dy * wx)
                else:
                    miss = math.sqrt(dx * dx + dy * dy)
                worst = max(worst, miss)
            return worst
        return residual

    # -- solving -----------------------------------------------------------------
    def run(self, *values: float) -> tuple[bool, tuple[tuple[int, float, float], ...], _State]:
        """Run the steps at ``values``: whether every loop closed, per loop ``(status, gap, margin)``, the state."""
        st = _State(self.ground, list(values))
        for kind, v, reference in zip(self.drive_kinds, values, self.references, strict=True):
            if kind is JointKind.R:
                delta = math.radians(v - reference)
                st.turn.append((math.cos(delta), math.sin(delta), delta))
            else:
                st.turn.append(None)
        for d, v in zip(self.plan.drives, values, strict=True):
            if d.kind is not JointKind.R:
                st.slide[d.name] = v
        for op in self.ops:
            op(st)
        loops = []
        for loop in self.plan.loops:
            entry = st.loops.get(loop.id)
            if entry is None:  # completed by placements alone: closed if its joints meet
                res = self.loop_residual[loop.id](st)
                entry = (_CLOSED, 0.0, 0.0) if res <= self.tolerance else (_UNREACHABLE, res, 0.0)
            loops.append(entry)
        return all(entry[0] == _CLOSED for entry in loops), tuple(loops), st

    def details(self, st: _State) -> Positions:
        """World positions of the pins and points (flat) and link rotations (as :class:`Program`)."""
        group = self.group
        return (tuple(v for where in self.joint_points.values() for v in where(st)),
                tuple(v for where in self.point_points.values() for v in where(st)),
                tuple(st.rot[group[link.name]] for link in self.plan.mechanism.links))

    def residuals(self, st: _State) -> tuple[float, ...]:
        """Each loop's largest joint mismatch."""
        return tuple(self.loop_residual[loop.id](st) for loop in self.plan.loops)


class Solver:
    """One pose of a plan on floats: compiled (:mod:`topo.kinematics.compiled`) when small, else step by step.

    Parameters
    ----------
    plan : AssemblyPlan
    """

    def __init__(self, plan: AssemblyPlan):
        self.plan = plan
        engine: Program | OnePose = compile_plan(plan) if len(plan.steps) <= MAX_STEPS else OnePose(plan)
        self.run, self.details, self.residuals = engine.run, engine.details, engine.residuals

    def solve(self, values: list[float]) -> Pose:
        """The pose at actuator ``values`` (floats, in the plan's actuator order)."""
        reachable, loops, state = self.run(*values)
        return Pose(self, values, reachable, loops, state)


class Pose:
    """One solved pose: statuses at once, positions and residuals when first asked for.

    Attributes
    ----------
    reachable : bool
    status : dict of str to int
        :class:`solvers.base.Status` per loop.
    gap : dict of str to float
    margin : dict of str to float
    """

    __slots__ = ("solver", "values", "reachable", "loops", "state", "_details", "_residuals")

    def __init__(self, solver: Solver, values: list[float], reachable: bool,
                 loops: tuple[tuple[int, float, float], ...], state: Any):
        self.solver, self.values, self.reachable, self.loops, self.state = solver, values, reachable, loops, state
        self._details: Positions | None = None
        self._residuals: tuple[float, ...] | None = None

    def _per_loop(self, k: int) -> dict[str, Any]:
        return {loop.id: entry[k] for loop, entry in zip(self.solver.plan.loops, self.loops, strict=True)}

    @property
    def status(self) -> dict[str, int]:
        return self._per_loop(0)

    @property
    def gap(self) -> dict[str, float]:
        return self._per_loop(1)

    @property
    def margin(self) -> dict[str, float]:
        return self._per_loop(2)

    def details(self) -> Positions:
        if self._details is None:
            self._details = self.solver.details(self.state)
        return self._details

    def joint(self, pin: str) -> XY:
        """World position of ``pin`` (its reference position where the pose is not reachable)."""
        plan = self.solver.plan
        if not self.reachable:
            return plan._reference_xy[pin]
        i = 2 * plan.mechanism.pins.index(pin)
        x, y = self.details()[0][i:i + 2]
        return x, y

    def loop_residual(self) -> dict[str, float]:
        """Per loop: the largest joint mismatch where it closed, else its gap."""
        if self._residuals is None:
            self._residuals = self.solver.residuals(self.state)
        residuals = self._residuals
        return {loop.id: (res if st == _CLOSED else gap) for loop, (st, gap, _), res
                in zip(self.solver.plan.loops, self.loops, residuals, strict=True)}

    def field(self, name: str) -> Any:
        """The :class:`Solution` field ``name`` as one-row arrays."""
        plan, reachable = self.solver.plan, self.reachable
        m = plan.mechanism
        if name == "inputs":
            return {d.name: np.array([v]) for d, v in zip(plan.drives, self.values, strict=True)}
        if name == "joints":
            refs = plan._reference_xy
            if not reachable:
                return {pin: np.array([refs[pin]], dtype=float) for pin in m.pins}
            rows = np.array(self.details()[0]).reshape(-1, 1, 2)  # one array, a row per pin
            return dict(zip(m.pins, rows, strict=True))
        if name == "points":
            refs = plan._reference_xy
            if not reachable:
                return {p.name: np.array([refs[p.name]], dtype=float) for p in m.points}
            rows = np.array(self.details()[1], dtype=float).reshape(-1, 1, 2)
            return dict(zip((p.name for p in m.points), rows, strict=True))
        if name == "angles":
            if not reachable:
                return {link.name: np.zeros(1) for link in m.links}
            return {link.name: np.array([math.atan2(s, c)]) for link, (c, s) in zip(m.links, self.details()[2],
                                                                                     strict=True)}
        if name == "reachable":
            return np.array([reachable])
        if name == "loop_reachable":
            return {k: np.array([v == _CLOSED]) for k, v in self.status.items()}
        if name == "gap":
            return {k: np.array([v], dtype=float) for k, v in self.gap.items()}
        if name == "margin":
            return {k: np.array([v], dtype=float) for k, v in self.margin.items()}
        if name == "status":
            return {k: np.array([v], dtype=np.int8) for k, v in self.status.items()}
        if name == "loop_residual":
            return {k: np.array([v], dtype=float) for k, v in self.loop_residual().items()}
        if name == "residual":
            return np.array([max([0.0, *self.loop_residual().values()])])
        if name == "branch":
            return np.array([any(v == _OTHER_BRANCH for v in self.status.values())])
        if name == "solvers":
            return dict(plan.solvers)
        if name == "modes":
            return {}   # one pose is no path: it keeps the drawing's mode
        if name == "mode_changes":
            return ()
        raise AttributeError(name)

    def solution(self) -> Solution:
        """The pose as a :class:`Solution` whose fields are built when first read."""
        return Solution.deferred(self.field)
