"""What the GUI page draws and offers: the scene of a mechanism.

The page never does kinematics. Once per mechanism the server sends it a
*scene*: which pins and points to draw, each link as an outline through
its pins and points, the loops (to paint the one at fault), one slider per
actuator with its range, the gaits, and the reachable region of the points
as a cloud of positions from a seeded random sample of the actuator ranges.
After that the page only receives solved poses.

Outlines are ordered by angle around the link's centroid at the reference
pose; a rigid motion keeps that order, so the polygon stays simple in every
pose.

Examples
--------
>>> from topo.loader import load
>>> m = load("lizard")
>>> [a["name"] for a in slider_specs(m, ("R1", "R5", "R11", "R12"), {})][:2]
['R1', 'R5']
>>> link_outline(m, "e")
['R8', 'R7', 'foot_fl']
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from topo.errors import UnknownNameError
from topo.loops import find_loops
from topo.model import JointKind, Mechanism

__all__ = ["describe", "link_outline", "slider_specs", "moving_pins", "REGION_SAMPLES"]

#: Random poses sampled for the reachable region.
REGION_SAMPLES = 4000


def link_outline(mechanism: Mechanism, link: str) -> list[str]:
    """Pins and points of ``link``, in angular order around their centroid."""
    names = list(mechanism.link_pins(link)) + list(mechanism.link_points(link))
    if len(names) < 3:
        return names
    xy = np.array([mechanism.position(n) for n in names])
    centre = xy.mean(axis=0)
    order = np.argsort(np.arctan2(xy[:, 1] - centre[1], xy[:, 0] - centre[0]), kind="stable")
    return [names[i] for i in order]


def moving_pins(mechanism: Mechanism) -> list[str]:
    """Pins not on the ground link (the ones that move).

    >>> from topo.loader import load
    >>> moving_pins(load("four-bar"))
    ['B', 'C']
    """
    return [p for p in mechanism.pins if mechanism.ground not in mechanism.pin_links(p)]


def slider_specs(mechanism: Mechanism, actuators: Sequence[str],
                 reference: Mapping[str, float]) -> list[dict[str, Any]]:
    """One slider per actuator: range, step, start value, unit and servo channel.

    An R actuator without a declared range spans [-180, 180]; a P actuator
    without one spans a quarter of the mechanism's size either side of its
    reference position (the file format gives it no natural bound).
    """
    specs = []
    for name in actuators:
        joint = mechanism.joint(name)
        try:
            declared = mechanism.actuator(name).range
        except UnknownNameError:  # a pair topo chose: no declared range
            declared = None
        revolute = joint.kind is JointKind.R
        if declared is not None:
            lo, hi = declared
        elif revolute:
            lo, hi = -180.0, 180.0
        else:
            half = 0.25 * mechanism.size
            lo, hi = -half, half
        start = float(reference.get(name, 0.5 * (lo + hi)))
        calibration = mechanism.hardware_for(name)
        specs.append({
            "name": name,
            "pin": joint.pin,
            "kind": joint.kind.value,
            "min": float(lo),
            "max": float(hi),
            "step": 0.5 if revolute else float(f"{(hi - lo) / 200:.3g}"),
            "value": min(max(start, lo), hi),
            "unit": "deg" if revolute else mechanism.units,
            "channel": None if calibration is None else calibration.channel,
        })
    return specs


def _region(mechanism: Mechanism, plan, specs: list[dict[str, Any]], samples: int,
            seed: int) -> tuple[dict[str, list[float]], np.ndarray]:
    """Reachable positions of the points (moving pins if none) and of everything, flat."""
    rng = np.random.default_rng(seed)
    inputs = {s["name"]: rng.uniform(s["min"], s["max"], samples) for s in specs}
    solution = plan.solve(inputs)
    ok = np.asarray(solution.reachable, dtype=bool) & ~np.asarray(solution.branch, dtype=bool)
    tracked = {n: solution.points[n] for n in solution.points} or \
        {n: solution.joints[n] for n in moving_pins(mechanism)}
    quantum = mechanism.size / 400.0
    region = {}
    for name, xy in tracked.items():
        # One dot per ~1/400 of the drawing: the cloud stays light to send.
        cells = np.unique(np.round(np.asarray(xy)[ok] / quantum), axis=0) * quantum
        region[name] = [round(float(v), 4) for v in cells.ravel()]
    everything = np.concatenate(
        [np.asarray(xy)[ok] for xy in list(solution.joints.values()) + list(solution.points.values())]
        or [np.zeros((0, 2))])
    return region, everything


def describe(mechanism: Mechanism, plan, *, backend: str | None = None,
             samples: int = REGION_SAMPLES, seed: int = 0) -> dict[str, Any]:
    """The scene the page builds its drawing and controls from (JSON-ready).

    Parameters
    ----------
    mechanism : Mechanism
    plan : AssemblyPlan
        From :func:`topo.analysis.assembly_plan`; solves the region sample.
    backend : str, optional
        Name of the backend the poses go to (None: drawn, not sent).
    samples, seed : int
        Size and seed of the random sample of the actuator ranges.
    """
    specs = slider_specs(mechanism, plan.actuators, plan.reference_inputs)
    region, reached = _region(mechanism, plan, specs, samples, seed)
    reference = np.array([j.at for j in mechanism.joints] + [p.at for p in mechanism.points])
    xy = np.concatenate([reference, reached])
    lo, hi = xy.min(axis=0), xy.max(axis=0)
    margin = 0.06 * max(float(np.hypot(*(hi - lo))), 1e-9)
    view = [float(lo[0] - margin), float(lo[1] - margin), float(hi[0] + margin), float(hi[1] + margin)]
    links = [{"name": link.name, "outline": link_outline(mechanism, link.name),
              "ground": link.name == mechanism.ground} for link in mechanism.links]
    return {
        "name": mechanism.name,
        "description": mechanism.description,
        "units": mechanism.units,
        "ground": mechanism.ground,
        "pins": [{"name": p, "ground": mechanism.ground in mechanism.pin_links(p)} for p in mechanism.pins],
        "points": [{"name": p.name, "link": p.link} for p in mechanism.points],
        "links": [link for link in links if link["outline"]],
        "loops": [{"id": loop.id, "links": list(loop.links), "joints": list(loop.joints)}
                  for loop in find_loops(mechanism)],
        "actuators": specs,
        "gaits": [{"name": g.name, "period": g.period, "frames": len(g.frames)} for g in mechanism.gaits],
        "region": region,
        "view": [v if math.isfinite(v) else 0.0 for v in view],
        "backend": backend,
    }
