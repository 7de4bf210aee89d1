"""The vector-loop equations of a problem derived with sympy (the oracle of the written-out form).

:func:`solvers.newton.loop_equations` writes the residual and the Jacobian
out from a problem's terms; here sympy builds the residual from the same
terms and differentiates it, independently of that hand-written derivative.
The result has the same contract (``(function, parameter_names, equations,
unknowns)``), so it can stand in for the solver's equations
(``benchmarks/bench_startup.py`` times the solver with it, as it was before
the equations were written out).

>>> from solvers.base import Cycle, Term
>>> cycle = Cycle((Term((1.0, 0.0), angle=0), Term((0.0, 1.0), angle=1)), "c0")
>>> f, names, m, n = compiled_equations(((("a", "b"), (), (cycle,), ())))
>>> residual, jacobian = f(0.0, 0.0, -1.0, -1.0)
>>> names, [float(v) + 0.0 for v in residual], [float(v) + 0.0 for v in jacobian]
(('c0.x', 'c0.y'), [0.0, 0.0], [0.0, -1.0, 1.0, 0.0])
"""

from __future__ import annotations

import functools
from collections.abc import Callable

from solvers.base import ProblemKey


@functools.lru_cache(maxsize=256)
def compiled_equations(key: ProblemKey) -> tuple[Callable[..., list[list[object]]], tuple[str, ...], int, int]:
    """Lambdified residual and Jacobian of a problem (``LoopProblem.key()``), derived with sympy.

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

    def param(name: str, part: str = "") -> sp.Symbol:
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
