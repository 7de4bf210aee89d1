"""Numeric closure: Newton-Raphson on the vector-loop equations.

Loops that no closed form covers (the forward kinematics of a 3-RRR
platform, a Stephenson III six-bar driven at its far link) are solved
numerically. The equations of a :class:`~solvers.base.LoopProblem` (two per
cycle, one per actuator relation) and their Jacobian are evaluated by
:func:`loop_equations`, written out from the terms of the problem (the
derivative of a turned segment ``R(θ) v`` is the segment turned a quarter
more, of a slide ``s w`` the direction ``w``): no derivation happens at
start-up. :func:`compiled_equations` derives the same residual and Jacobian
with sympy; it is the reference the direct form is tested against, and is
imported only when asked for.

The iteration is Levenberg-Marquardt (Newton with a damping that vanishes as
it converges, so it keeps Newton's quadratic convergence near a root and
settles on the least-squares minimum of the closure residual where the loop
cannot close: that residual is the gap). Starting points:

* **independent samples** are reached by continuation from the reference
  pose: the known quantities move from their reference values to each
  sample's in a few steps, Newton following;
* **a path** (``path=True``, samples in order, such as an interpolated gait)
  is followed sample to sample, with sub-steps where a step is too long;
* after an unreachable gap, or where continuation fails (a fold of the
  reference circuit), the solver **reseeds**: continuation from the
  reference again, then several starting points at once; it keeps a
  solution in the reference assembly mode, or reports ``OTHER_BRANCH`` when
  it finds only others.

The assembly mode of a numeric problem is the sign of the Jacobian's
determinant in the reference pose. Modes are separated by the singular poses
where it vanishes (for an RRR dyad the determinant is ``l1 l2 sin`` of the
angle between the two links, so this is exactly the dyad's orientation sign);
a solution whose sign differs is in another mode. Several solutions of a
coupled problem can share that sign, so a solution reached only from a fresh
starting point must also match every orientation sign of the reference pose
(the cross products of consecutive vectors around each cycle, the spec's
"rigid triangles"); continuation needs no such test, it cannot jump.

Examples
--------
Two unit bars from the origin reaching (1.5, 0):

>>> from solvers.base import Cycle, LoopProblem, Term
>>> p = LoopProblem(("b", "c"), (), (Cycle((Term((0.0, 1.0), angle=0), Term((1.0, -1.0), angle=1)), "c0"),),
...                 reference={"c0": (-1.0, 0.0)})
>>> r = NewtonSolver().solve(p, {"c0": (-1.5, 0.0)}, scale=2.0)
>>> int(r.status), round(float(r.rotations[0][0]), 9)   # cos of the first bar's turn
(0, 0.909059343)
"""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from .base import BlockResult, LoopProblem, Status

__all__ = ["NewtonSolver", "compiled_equations", "loop_equations"]

#: Residual (times the mechanism's size) below which a loop counts as closed.
CLOSURE_TOLERANCE = 1e-12
#: Continuation steps from the reference pose to an independent sample.
CONTINUATION_STEPS = 8
#: Extra random starting points tried when continuation does not reach a sample.
RESTARTS = 12


@functools.lru_cache(maxsize=256)
def loop_equations(key: tuple[Any, ...]) -> tuple[Callable[..., Any], tuple[str, ...], int, int]:
    """Residual and Jacobian of a problem (``LoopProblem.key()``), written out without sympy.

    Same contract and parameter order as :func:`compiled_equations`:
    returns ``(function, parameter_names, equations, unknowns)``, where
    ``function(*unknowns, *parameters)`` returns the residual list and the
    row-major Jacobian list (entries may be scalars where constant).

    >>> from solvers.base import Cycle, Term
    >>> cycle = Cycle((Term((1.0, 0.0), angle=0), Term((0.0, 1.0), angle=1)), "c0")
    >>> f, names, m, n = loop_equations(((("a", "b"), (), (cycle,), ())))
    >>> names, m, n
    (('c0.x', 'c0.y'), 2, 2)
    >>> residual, jacobian = f(0.0, 0.0, -1.0, -1.0)
    >>> [float(v) + 0.0 for v in residual], [float(v) + 0.0 for v in jacobian]   # + 0.0: no signed zeros
    ([0.0, 0.0], [0.0, -1.0, 1.0, 0.0])
    """
    angles, slides, cycles, relations = key
    n_angles = len(angles)
    n = n_angles + len(slides)
    names: list[str] = []

    def param(full: str) -> int:
        if full not in names:
            names.append(full)
        return names.index(full)

    # per cycle: (offset x, y parameter indices or None, terms as (angle, vector, slide, direction, sign))
    layout = []
    for cycle in cycles:
        offset = (param(cycle.offset + ".x"), param(cycle.offset + ".y")) if cycle.offset else None
        terms = []
        for term in cycle.terms:
            direction = None
            if term.angle is None:
                direction = (param(term.direction + ".x"), param(term.direction + ".y"))
            vector = None if term.vector is None else (float(term.vector[0]), float(term.vector[1]))
            slide = None if term.slide is None else n_angles + term.slide
            terms.append((term.angle, vector, slide, direction, float(term.sign)))
        layout.append((offset, terms))
    rel_layout = [(rel.kind, rel.first, rel.second, param(rel.value)) for rel in relations]

    def function(*args: Any) -> tuple[list[Any], list[Any]]:
        x, p = args[:n], args[n:]
        trig: dict[int, tuple[Any, Any]] = {}
        residual: list[Any] = []
        jacobian: list[Any] = []
        for offset, terms in layout:
            ex, ey = (p[offset[0]], p[offset[1]]) if offset else (0.0, 0.0)
            row_x: list[Any] = [0.0] * n
            row_y: list[Any] = [0.0] * n
            for angle, vector, slide, direction, sign in terms:
                if angle is not None and vector is not None:
                    if angle not in trig:
                        trig[angle] = (np.cos(x[angle]), np.sin(x[angle]))
                    c, s = trig[angle]
                    vx, vy = c * vector[0] - s * vector[1], s * vector[0] + c * vector[1]
                elif direction is not None:
                    vx, vy = p[direction[0]], p[direction[1]]
                else:  # a problem the planner never builds (a term with neither)
                    raise ValueError("a term needs an angle and a vector, or a direction")
                if slide is not None:
                    row_x[slide] = row_x[slide] + sign * vx
                    row_y[slide] = row_y[slide] + sign * vy
                    if angle is not None:  # d(s R v)/dθ = s R(θ + 90°) v
                        row_x[angle] = row_x[angle] - sign * x[slide] * vy
                        row_y[angle] = row_y[angle] + sign * x[slide] * vx
                    vx, vy = x[slide] * vx, x[slide] * vy
                elif angle is not None:
                    row_x[angle] = row_x[angle] - sign * vy
                    row_y[angle] = row_y[angle] + sign * vx
                ex, ey = ex + sign * vx, ey + sign * vy
            residual += [ex, ey]
            jacobian += row_x + row_y
        for kind, first, second, value in rel_layout:
            row: list[Any] = [0.0] * n
            if kind == "angle":
                residual.append(x[first] - x[second] - p[value])
                row[first] += 1.0
                row[second] -= 1.0
            else:
                residual.append(x[n_angles + first] - p[value])
                row[n_angles + first] += 1.0
            jacobian += row
        return residual, jacobian

    return function, tuple(names), 2 * len(cycles) + len(relations), n


@functools.lru_cache(maxsize=256)
def compiled_equations(key: tuple) -> tuple[Callable, tuple[str, ...], int, int]:
    """Lambdified residual and Jacobian of a problem (``LoopProblem.key()``), derived with sympy.

    The reference for :func:`loop_equations` (which the solver uses).

    Returns ``(function, parameter_names, equations, unknowns)``;
    ``function(*unknowns, *parameters)`` returns the residual list and the
    row-major Jacobian list (entries may be scalars where constant).
    """
    import sympy as sp

    angles, slides, cycles, relations = key
    theta = sp.symbols(f"theta0:{len(angles)}", real=True)
    slide = sp.symbols(f"s0:{len(slides)}", real=True)
    names: list[str] = []
    symbol: dict[str, sp.Symbol] = {}

    def param(name: str, part: str = ""):
        full = name + part
        if full not in symbol:
            symbol[full] = sp.Symbol(f"p{len(symbol)}", real=True)
            names.append(full)
        return symbol[full]

    equations = []
    for cycle in cycles:
        ex = param(cycle.offset, ".x") if cycle.offset else sp.Integer(0)
        ey = param(cycle.offset, ".y") if cycle.offset else sp.Integer(0)
        for term in cycle.terms:
            if term.angle is not None:
                c, s = sp.cos(theta[term.angle]), sp.sin(theta[term.angle])
                x, y = (sp.Float(v) for v in term.vector)
                vx, vy = c * x - s * y, s * x + c * y
            else:
                vx, vy = param(term.direction, ".x"), param(term.direction, ".y")
            if term.slide is not None:
                vx, vy = slide[term.slide] * vx, slide[term.slide] * vy
            ex, ey = ex + term.sign * vx, ey + term.sign * vy
        equations += [ex, ey]
    for rel in relations:
        if rel.kind == "angle":
            equations.append(theta[rel.first] - theta[rel.second] - param(rel.value))
        else:
            equations.append(slide[rel.first] - param(rel.value))
    residual = sp.Matrix(equations)
    unknowns = list(theta) + list(slide)
    jacobian = residual.jacobian(unknowns)
    function = sp.lambdify(unknowns + [symbol[n] for n in names], [list(residual), list(jacobian)],
                           modules="numpy", cse=True)
    return function, tuple(names), len(equations), len(unknowns)


class _System:
    """A problem's compiled equations evaluated on flat sample arrays."""

    def __init__(self, problem: LoopProblem):
        self.problem = problem
        self.function, self.names, self.m, self.n = loop_equations(problem.key())
        self.square = self.m == self.n
        self.angles = len(problem.angles)
        self.directions = {t.direction for c in problem.cycles for t in c.terms if t.direction}

    def flat_params(self, problem: LoopProblem, params: Mapping) -> tuple[dict[str, np.ndarray], tuple]:
        arrays: dict[str, np.ndarray] = {}
        for name in self.names:
            base, _, part = name.rpartition(".")
            if part in ("x", "y"):
                arrays[name] = np.asarray(params[base][0 if part == "x" else 1], dtype=float)
            else:
                arrays[name] = np.asarray(params[name], dtype=float)
        shape = np.broadcast_shapes(*(a.shape for a in arrays.values())) if arrays else ()
        flat = {k: np.broadcast_to(a, shape).reshape(-1) for k, a in arrays.items()}
        return flat, shape

    def reference_params_like(self, flat: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
        """The reference parameters, as arrays of one sample."""
        return self.reference_params(self.problem)

    def reference_params(self, problem: LoopProblem) -> dict[str, np.ndarray]:
        out = {}
        for name in self.names:
            base, _, part = name.rpartition(".")
            if part in ("x", "y"):
                out[name] = np.array([float(problem.reference[base][0 if part == "x" else 1])])
            else:
                out[name] = np.array([float(problem.reference.get(name, 0.0))])
        return out

    def orientation(self, x: np.ndarray, p: Mapping[str, np.ndarray]) -> np.ndarray:
        """Signs (S, pairs) of the cross products of consecutive vectors around each cycle.

        The known part of a cycle counts as one vector; for a dyad these are
        the signs of its triangle. Exactly collinear pairs give 0.
        """
        signs = []
        for cycle in self.problem.cycles:
            vectors = []
            if cycle.offset:
                vectors.append((np.broadcast_to(p[cycle.offset + ".x"], x.shape[:1]),
                                np.broadcast_to(p[cycle.offset + ".y"], x.shape[:1])))
            for term in cycle.terms:
                if term.angle is not None:
                    c, s = np.cos(x[:, term.angle]), np.sin(x[:, term.angle])
                    vx, vy = c * term.vector[0] - s * term.vector[1], s * term.vector[0] + c * term.vector[1]
                else:
                    vx = np.broadcast_to(p[term.direction + ".x"], x.shape[:1])
                    vy = np.broadcast_to(p[term.direction + ".y"], x.shape[:1])
                if term.slide is not None:
                    amount = x[:, self.angles + term.slide]
                    vx, vy = amount * vx, amount * vy
                vectors.append((term.sign * vx, term.sign * vy))
            for k in range(len(vectors)):
                (ax, ay), (bx, by) = vectors[k], vectors[(k + 1) % len(vectors)]
                signs.append(np.sign(ax * by - ay * bx))
        return np.stack(signs, 1) if signs else np.zeros((x.shape[0], 0))

    def __call__(self, x: np.ndarray, p: Mapping[str, np.ndarray]):
        """Residual (S, m) and Jacobian (S, m, n) at unknowns ``x`` (S, n)."""
        count = x.shape[0]
        f, j = self.function(*x.T, *(p[name] for name in self.names))
        residual = np.empty((count, self.m))
        for k, value in enumerate(f):
            residual[:, k] = value
        jac = np.empty((count, self.m * self.n))
        for k, value in enumerate(j):
            jac[:, k] = value
        return residual, jac.reshape(count, self.m, self.n)


def _take(p: Mapping[str, np.ndarray], index) -> dict[str, np.ndarray]:
    return {k: v[index] for k, v in p.items()}


def _blend(start: Mapping[str, np.ndarray], end: Mapping[str, np.ndarray], t: float,
           directions=()) -> dict[str, np.ndarray]:
    out = {k: (1.0 - t) * start[k] + t * end[k] for k in end}
    for base in directions:  # known slide directions stay unit vectors along the way
        norm = np.hypot(out[base + ".x"], out[base + ".y"])
        norm = np.where(norm > 0, norm, 1.0)
        out[base + ".x"] = out[base + ".x"] / norm
        out[base + ".y"] = out[base + ".y"] / norm
    return out


def _levenberg_marquardt(system: _System, x: np.ndarray, p: Mapping[str, np.ndarray], tol: float,
                         scale: float, iterations: int = 60):
    """Refine ``x`` (S, n) in place; return the squared residual norms (S,)."""
    f, jac = system(x, p)
    f2 = np.einsum("sm,sm->s", f, f)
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
        ft, jt_new = system(trial, _take(p, index))
        f2t = np.einsum("sm,sm->s", ft, ft)
        better = f2t < f2[index]
        good = index[better]
        x[good], f[good], jac[good], f2[good] = trial[better], ft[better], jt_new[better], f2t[better]
        damping[good] = np.maximum(damping[good] * 0.1, 1e-15)
        damping[index[~better]] *= 10.0
        tiny = np.max(np.abs(step), axis=1) <= 1e-15 * (1.0 + np.max(np.abs(x[index]), axis=1))
        active[index] = (f2[index] > tol * tol) & (damping[index] < 1e12) & ~(tiny & ~better)
    return f2


def _distance(system: _System, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Largest difference of unknowns (S,), rotations compared modulo a full turn."""
    d = x - y
    d[:, :system.angles] = (d[:, :system.angles] + np.pi) % (2 * np.pi) - np.pi
    return np.max(np.abs(d), axis=1) if d.shape[1] else np.zeros(d.shape[0])


def _continuous(system: _System, x: np.ndarray, status: np.ndarray, p: Mapping[str, np.ndarray],
                scale: float) -> np.ndarray:
    """(S - 1,) True where solution ``i`` is where a Newton step from solution ``i - 1`` lands.

    Both must be closed in the drawn mode; a step from ``x[i - 1]`` with
    the parameters of sample ``i`` must land within a tenth of the distance
    between them (Newton contracts toward that root: following the path
    from ``i - 1`` finds it).
    """
    ok = (status[1:] == Status.CLOSED) & (status[:-1] == Status.CLOSED)
    index = np.flatnonzero(ok) + 1
    if index.size == 0:
        return ok
    start = x[index - 1]
    f, jac = system(start, _take(p, index))
    landed = start - (np.linalg.pinv(jac) @ f[:, :, None])[:, :, 0]
    miss = _distance(system, landed, x[index])
    span = _distance(system, x[index], start)
    ok[index - 1] = miss <= 0.1 * span + 1e-9 * (1.0 + scale)
    return ok


def _sign(system: _System, x: np.ndarray, p: Mapping[str, np.ndarray]) -> np.ndarray:
    if not system.square or x.shape[0] == 0:
        return np.zeros(x.shape[0], dtype=int)
    _, jac = system(x, p)
    return np.sign(np.linalg.det(jac)).astype(int)


class NewtonSolver:
    """Newton-Raphson (Levenberg-Marquardt) on the vector-loop equations of any problem."""

    name = "newton"
    analytic = False

    def supports(self, problem: LoopProblem) -> bool:
        return problem.unknowns > 0 and problem.equations >= problem.unknowns

    def mode(self, problem: LoopProblem, scale: float = 1.0) -> int:
        """Sign of the Jacobian's determinant in the reference pose (0: not square or singular)."""
        system = _System(problem)
        if not system.square:
            return 0
        ref = system.reference_params(problem)
        _, jac = system(np.zeros((1, system.n)), ref)
        det = float(np.linalg.det(jac[0]))
        # a determinant is a product of n lengths: compare with scale**n
        return 0 if abs(det) <= 1e-9 * scale ** system.n else int(np.sign(det))

    def singular_reference(self, problem: LoopProblem, scale: float) -> bool:
        return _System(problem).square and self.mode(problem, scale) == 0

    def solve(self, problem: LoopProblem, params: Mapping, *, scale: float = 1.0, guess=None,
              path: bool = False, detail: bool = True) -> BlockResult:
        """Solve every sample.

        Parameters
        ----------
        problem : LoopProblem
        params : mapping
            Known vectors ``(x, y)`` and relation values, broadcasting together.
        scale : float
            Size of the mechanism (tolerances are relative to it).
        guess : array_like, optional
            Starting unknowns, shape (n,) or (S, n) (rotations then slides):
            Newton runs from there alone, and a solution in another mode is
            reported as ``OTHER_BRANCH``.
        path : bool
            The samples are a path, in order: follow it (1-D samples only).
        detail : bool
            False: no margins (the Jacobian's singular values) and no final
            polishing step (the closure tolerance is 1e-12 of the size).
        """
        system = _System(problem)
        flat, shape = system.flat_params(problem, params)
        count = int(np.prod(shape)) if shape else 1
        if not flat:
            count = 1
        tol = CLOSURE_TOLERANCE * scale
        mode = self.mode(problem, scale)
        ref = system.reference_params(problem)
        modes = None
        if guess is not None:
            x = np.array(np.broadcast_to(np.asarray(guess, dtype=float), (count, system.n)))
            f2 = _levenberg_marquardt(system, x, flat, tol, scale)
            status = self._classify(system, x, flat, f2, tol, mode)
        elif path and len(shape) == 1:
            x, f2, status, modes = self._follow(system, flat, ref, count, tol, scale, mode)
            modes = modes.reshape(shape) if mode else None
        else:
            x, f2, status = self._independent(system, flat, ref, count, tol, scale, mode)
        result = self._result(system, problem, x, flat, f2, status, shape, detail)
        return result if modes is None else dataclasses.replace(result, modes=modes)

    # -- strategies --------------------------------------------------------
    def _classify(self, system, x, p, f2, tol, mode) -> np.ndarray:
        status = np.where(f2 <= tol * tol, Status.CLOSED, Status.UNREACHABLE).astype(np.int8)
        if mode:
            closed = status == Status.CLOSED
            wrong = np.zeros_like(closed)
            wrong[closed] = _sign(system, x[closed], _take(p, closed)) != mode
            status[wrong] = Status.OTHER_BRANCH
        return status

    def _continue(self, system, x, start, end, tol, scale, steps, mode, final: int = 60):
        """Move from parameters ``start`` to ``end`` in ``steps``; x is updated in place."""
        flipped = np.zeros(x.shape[0], dtype=bool)
        for k in range(1, steps + 1):
            pk = _blend(start, end, k / steps, system.directions) if k < steps else end
            f2 = _levenberg_marquardt(system, x, pk, tol if k == steps else tol * 1e3, scale,
                                      iterations=final if k == steps else 12)
            if mode:
                flipped |= _sign(system, x, pk) == -mode
        return f2, flipped

    def _independent(self, system, p, ref, count, tol, scale, mode):
        x = np.zeros((count, system.n))
        start = {k: np.broadcast_to(v, (count,)) for k, v in ref.items()}
        f2, _ = self._continue(system, x, start, p, tol, scale, CONTINUATION_STEPS, mode)
        status = self._classify(system, x, p, f2, tol, mode)
        retry = np.flatnonzero(status != Status.CLOSED)
        if retry.size:
            self._restart(system, x, f2, status, retry, p, tol, scale, mode)
        return x, f2, status

    def _restart(self, system, x, f2, status, index, p, tol, scale, mode):
        """Several starting points for samples ``index`` at once; keep the reference mode if found."""
        rng = np.random.default_rng(20240)
        count, n = index.size, system.n
        spread = np.array([np.pi] * system.angles + [scale] * (n - system.angles))
        starts = [np.zeros((count, n))] + [rng.uniform(-1.0, 1.0, (count, n)) * spread for _ in range(RESTARTS)]
        trial = np.concatenate(starts)
        sub = _take(p, np.tile(index, len(starts)))
        tf2 = _levenberg_marquardt(system, trial, sub, tol, scale, iterations=40)
        ts = self._classify(system, trial, sub, tf2, tol, mode)
        # a solution found from a fresh start is the reference mode only if every orientation sign
        # of the reference pose agrees as well (the determinant's sign alone is shared by several)
        ref = system.reference_params(system.problem)
        wanted = system.orientation(np.zeros((1, n)), ref)[0]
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

    def _step(self, system, x, f2, status, modes, batch, i, p, tol, scale, mode):
        """Continue the path from sample ``i - 1`` to ``i`` (arrays updated in place).

        A continuation that stays in the current mode is taken as before
        (one step, else 4 or 16 sub-steps). Where none does, the path passes
        a singularity: the candidates are the continuation across it and the
        batch solution in the drawn mode, and the path takes the one nearest
        its previous pose. After a sample that did not close it restarts
        from the batch (the drawn mode).
        """
        bx, bf2, bstatus = batch
        pi = _take(p, slice(i, i + 1))
        current = int(modes[i - 1])
        if status[i - 1] != Status.CLOSED:
            x[i], f2[i], status[i], modes[i] = bx[i], bf2[i], bstatus[i], mode
            return
        px, pp = x[i - 1:i].copy(), _take(p, slice(i - 1, i))
        trial = px
        for steps in (1, 4, 16):
            trial = px.copy()
            tf2, flipped = self._continue(system, trial, pp, pi, tol, scale, steps, current, final=30)
            ts = self._classify(system, trial, pi, tf2, tol, current)
            if ts[0] == Status.CLOSED and not flipped[0]:
                x[i], f2[i], status[i], modes[i] = trial[0], tf2[0], ts[0], current
                return
        candidates = []
        if tf2[0] <= tol * tol:   # the continuation across the singularity closed
            sign = int(_sign(system, trial, pi)[0]) if mode else 0
            candidates.append((trial[0], tf2[0], sign or current))
        if bstatus[i] == Status.CLOSED:
            candidates.append((bx[i], bf2[i], mode))
        if not candidates:
            x[i], f2[i], status[i], modes[i] = bx[i], bf2[i], bstatus[i], mode
            return
        near = min(candidates, key=lambda c: _distance(system, c[0][None], px)[0])
        x[i], f2[i], status[i], modes[i] = near[0], near[1], Status.CLOSED, near[2]

    def _follow_each(self, system, p, ref, count, tol, scale, mode):
        """Follow the samples in order, each continued from the one before (the reference of ``_follow``)."""
        batch = self._independent(system, p, ref, count, tol, scale, mode)
        x, f2, status = (a.copy() for a in batch)
        modes = np.full(count, mode, dtype=np.int8)
        for i in range(1, count):
            self._step(system, x, f2, status, modes, batch, i, p, tol, scale, mode)
        return x, f2, status, modes

    def _follow(self, system, p, ref, count, tol, scale, mode):
        """Follow the samples in order, reusing the batch wherever it is continuous.

        The batch (every sample from the reference pose) is taken wherever a
        Newton step from the sample before lands on it (so continuing the
        path from there would find the same root, in the same mode); the
        path is continued sample by sample (:meth:`_step`) from the first
        sample where that fails until it is back on the batch solution.
        """
        batch = self._independent(system, p, ref, count, tol, scale, mode)
        x, f2, status = (a.copy() for a in batch)
        modes = np.full(count, mode, dtype=np.int8)
        if count < 2:
            return x, f2, status, modes
        smooth = _continuous(system, batch[0], batch[2], p, scale)
        events = np.flatnonzero(~smooth) + 1
        i, on_batch, k = 1, True, 0
        while i < count:
            if on_batch:
                while k < events.size and events[k] < i:
                    k += 1
                if k == events.size:
                    break
                i = int(events[k])
            self._step(system, x, f2, status, modes, batch, i, p, tol, scale, mode)
            on_batch = bool(modes[i] == mode and status[i] == batch[2][i]
                            and _distance(system, x[i:i + 1], batch[0][i:i + 1])[0] <= 1e-7 * (1.0 + scale))
            i += 1
        return x, f2, status, modes

    def _result(self, system, problem, x, p, f2, status, shape, detail=True) -> BlockResult:
        closed = status == Status.CLOSED
        if detail and closed.any():  # one more Newton step takes a converged root to round-off
            index = np.flatnonzero(closed)
            sub = _take(p, index)
            f, jac = system(x[index], sub)
            trial = x[index] - (np.linalg.pinv(jac) @ f[:, :, None])[:, :, 0]
            ft, _ = system(trial, sub)
            better = np.einsum("sm,sm->s", ft, ft) < np.einsum("sm,sm->s", f, f)
            x[index[better]] = trial[better]
        na = len(problem.angles)
        margin = np.zeros(x.shape[0])
        if detail and closed.any():
            _, jac = system(x[closed], _take(p, closed))
            margin[closed] = np.linalg.svd(jac, compute_uv=False)[:, -1]
        angles = np.where(closed[:, None], x[:, :na], 0.0)
        slides = np.where(closed[:, None], x[:, na:], 0.0)
        gap = np.where(status == Status.UNREACHABLE, np.sqrt(f2), 0.0)

        def shaped(a):
            return a.reshape(shape)

        return BlockResult(
            rotations=tuple((shaped(np.cos(angles[:, k])), shaped(np.sin(angles[:, k]))) for k in range(na)),
            slides=tuple(shaped(slides[:, k]) for k in range(slides.shape[1])),
            status=shaped(status.astype(np.int8)),
            gap=shaped(gap),
            margin=shaped(margin),
        )
