"""The Newton solver: a :class:`~solvers.PositionSolver` for any square or over-determined problem.

:class:`NewtonSolver` ties the parts of this package together: the
equations (:mod:`solvers.newton.equations`), the iteration from the
reference pose or a guess (:mod:`solvers.newton.iteration`), the path
(:mod:`solvers.newton.path`), and the result: a last Newton step to
round-off, the margin (the Jacobian's smallest singular value) and the
status per sample.

Examples
--------
>>> from solvers.base import Cycle, LoopProblem, Term
>>> p = LoopProblem(("b", "c"), (), (Cycle((Term((0.0, 1.0), angle=0), Term((1.0, -1.0), angle=1)), "c0"),),
...                 reference={"c0": (-1.0, 0.0)})
>>> NewtonSolver().supports(p), NewtonSolver().mode(p)   # the determinant's sign in the drawing
(True, -1)
"""

from __future__ import annotations

import dataclasses

import numpy as np
from numpy.typing import ArrayLike

from ..base import BlockResult, FloatArray, LoopProblem, Params, Status, StatusArray
from . import path as path_following
from .equations import FlatParams, System, take
from .iteration import CLOSURE_TOLERANCE, classify, independent, levenberg_marquardt

__all__ = ["NewtonSolver"]


class NewtonSolver:
    """Newton-Raphson (Levenberg-Marquardt) on the vector-loop equations of any problem."""

    name = "newton"
    analytic = False

    def supports(self, problem: LoopProblem) -> bool:
        return problem.unknowns > 0 and problem.equations >= problem.unknowns

    def mode(self, problem: LoopProblem, scale: float = 1.0) -> int:
        """Sign of the Jacobian's determinant in the reference pose (0: not square or singular)."""
        system = System(problem)
        if not system.square:
            return 0
        _, jac = system(np.zeros((1, system.n)), system.reference_params())
        det = float(np.linalg.det(jac[0]))
        # a determinant is a product of n lengths: compare with scale**n
        return 0 if abs(det) <= 1e-9 * scale ** system.n else int(np.sign(det))

    def singular_reference(self, problem: LoopProblem, scale: float) -> bool:
        return System(problem).square and self.mode(problem, scale) == 0

    def solve(self, problem: LoopProblem, params: Params, *, scale: float = 1.0, guess: ArrayLike | None = None,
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
        system = System(problem)
        flat, shape = system.flat_params(params)
        count = int(np.prod(shape)) if shape else 1
        if not flat:
            count = 1
        tol = CLOSURE_TOLERANCE * scale
        mode = self.mode(problem, scale)
        ref = system.reference_params()
        modes = None
        if guess is not None:
            x = np.array(np.broadcast_to(np.asarray(guess, dtype=float), (count, system.n)))
            f2 = levenberg_marquardt(system, x, flat, tol, scale)
            status = classify(system, x, flat, f2, tol, mode)
        elif path and len(shape) == 1:
            x, f2, status, followed = path_following.follow(system, flat, ref, count, tol, scale, mode)
            modes = followed.reshape(shape) if mode else None
        else:
            x, f2, status = independent(system, flat, ref, count, tol, scale, mode)
        result = _result(system, x, flat, f2, status, shape, detail)
        return result if modes is None else dataclasses.replace(result, modes=modes)


def _result(system: System, x: FloatArray, p: FlatParams, f2: FloatArray, status: StatusArray,
            shape: tuple[int, ...], detail: bool = True) -> BlockResult:
    """The solver's result, shaped as the samples: rotations, slides, status, gap and margin."""
    closed = status == Status.CLOSED
    if detail and closed.any():  # one more Newton step takes a converged root to round-off
        index = np.flatnonzero(closed)
        sub = take(p, index)
        f, jac = system(x[index], sub)
        trial = x[index] - (np.linalg.pinv(jac) @ f[:, :, None])[:, :, 0]
        ft, _ = system(trial, sub)
        better = np.einsum("sm,sm->s", ft, ft) < np.einsum("sm,sm->s", f, f)
        x[index[better]] = trial[better]
    na = system.angles
    margin = np.zeros(x.shape[0])
    if detail and closed.any():
        _, jac = system(x[closed], take(p, closed))
        margin[closed] = np.linalg.svd(jac, compute_uv=False)[:, -1]
    angles = np.where(closed[:, None], x[:, :na], 0.0)
    slides = np.where(closed[:, None], x[:, na:], 0.0)
    gap = np.where(status == Status.UNREACHABLE, np.sqrt(f2), 0.0)

    def shaped(a: FloatArray) -> FloatArray:
        return a.reshape(shape)

    return BlockResult(
        rotations=tuple((shaped(np.cos(angles[:, k])), shaped(np.sin(angles[:, k]))) for k in range(na)),
        slides=tuple(shaped(slides[:, k]) for k in range(slides.shape[1])),
        status=status.astype(np.int8).reshape(shape),
        gap=shaped(gap),
        margin=shaped(margin),
    )
