"""Constraints of a design search: how far a candidate is from acceptable.

Each constraint maps a candidate mechanism to a *violation*, 0 when it holds
and growing with how badly it fails; the search adds a penalty for any
violation (:data:`topo.optimize.search.PENALTY`), so infeasible candidates
rank behind every feasible one and among themselves by their violation. A
candidate whose file cannot even be loaded (a length that cannot be
assembled, a gait frame out of range or beyond a servo's limits) fails
before any constraint and takes the largest penalty.

``assembles: true`` (or ``{samples: N}``)
    Each actuator swept alone over its range (N values, default 90; the
    others at their reference values, followed as a path) assembles
    everywhere. Violation: the fraction of poses that do not.
``gaits: [NAME, ...]``
    Every pose of these gaits (key frames and the steps between them at
    50 Hz) assembles. Violation: the fraction that do not.
``lengths: [LOW, HIGH]``
    Every binary link (joint to joint) is between LOW and HIGH long.
    Violation: the total excess, relative to the mechanism's size.

Examples
--------
>>> from topo.loader import load
>>> violation(load("four-bar"), {"assembles": True, "lengths": [1.0, 5.0]})
0.0
>>> round(violation(load("four-bar"), {"lengths": [2.0, 5.0]}), 4) > 0
True
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from topo.model import Mechanism

__all__ = ["CONSTRAINTS", "check_constraint", "violation"]

#: Constraint name -> one-line description.
CONSTRAINTS = {
    "assembles": "each actuator's range assembles (true, or {samples: N})",
    "gaits": "every pose of these gaits assembles (a list of gait names)",
    "lengths": "every binary link's length in [LOW, HIGH]",
}


def check_constraint(name: str, value: Any, mechanism: Mechanism) -> str | None:
    """What is wrong with constraint ``name: value`` for ``mechanism``, or None."""
    if name == "assembles":
        if value is True or value is False:
            return None
        samples = value.get("samples") if isinstance(value, dict) and set(value) <= {"samples"} else None
        if isinstance(samples, int) and not isinstance(samples, bool) and 2 <= samples <= 100_000:
            return None
        return "assembles: expected true, false or {samples: N} with N from 2 to 100000"
    if name == "gaits":
        names = {g.name for g in mechanism.gaits}
        if not isinstance(value, list) or not value or not all(isinstance(v, str) for v in value):
            return "gaits: expected a list of gait names"
        missing = [v for v in value if v not in names]
        return f"gaits: no gait {missing[0]!r} in {mechanism.name}" if missing else None
    if name == "lengths":
        ok = (isinstance(value, list) and len(value) == 2
              and all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in value)
              and 0 <= value[0] < value[1])
        return None if ok else "lengths: expected [LOW, HIGH] with 0 <= LOW < HIGH"
    return f"unknown constraint {name!r} (known: {', '.join(CONSTRAINTS)})"


def _unassembled_share(mechanism: Mechanism, samples: int) -> float:
    from topo.analysis import assembly_plan
    from topo.optimize.objectives import _sweep_values

    plan = assembly_plan(mechanism)
    shares = []
    for name in plan.actuators:
        declared = {a.joint: a for a in mechanism.actuators}
        if (name not in declared or declared[name].range is None) and mechanism.joint(name).kind.name == "P":
            continue
        values, _ = _sweep_values(mechanism, name, samples)
        shares.append(1.0 - float(plan.solve({name: values}, path=True).reachable.mean()))
    return float(np.mean(shares)) if shares else 0.0


def _gait_share(mechanism: Mechanism, names: list[str]) -> float:
    from topo.analysis import assembly_plan
    from topo.kinematics.gaits import sample

    plan = assembly_plan(mechanism)
    shares = []
    for name in names:
        _, values = sample(mechanism.gait(name), plan.actuators, 50.0)
        shares.append(1.0 - float(plan.solve(values, path=True).reachable.mean()))
    return float(np.mean(shares))


def _length_excess(mechanism: Mechanism, low: float, high: float) -> float:
    excess = 0.0
    for link in mechanism.links:
        pins = mechanism.link_pins(link.name)
        if len(pins) != 2 or link.name == mechanism.ground:
            continue
        (ax, ay), (bx, by) = (mechanism.pin_position(p) for p in pins)
        length = math.hypot(bx - ax, by - ay)
        excess += max(0.0, low - length) + max(0.0, length - high)
    xy = np.array([j.at for j in mechanism.joints] + [p.at for p in mechanism.points], dtype=float)
    size = float(np.hypot(*(xy.max(0) - xy.min(0)))) or 1.0
    return excess / size


def violation(mechanism: Mechanism, constraints: Mapping[str, Any]) -> float:
    """The total violation of ``constraints`` (checked with :func:`check_constraint`) by ``mechanism``."""
    total = 0.0
    for name, value in constraints.items():
        if name == "assembles" and value:
            total += _unassembled_share(mechanism, value["samples"] if isinstance(value, dict) else 90)
        elif name == "gaits":
            total += _gait_share(mechanism, list(value))
        elif name == "lengths":
            total += _length_excess(mechanism, float(value[0]), float(value[1]))
    return total
