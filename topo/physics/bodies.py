"""Bodies: how the links of a mechanism become pymunk bodies.

A link's body frame coincides with the world frame at the reference pose
(the convention of :mod:`topo.model`), so the body coordinates of a joint
or point are its reference position (:func:`reference_geometry`). The shape
gives the link its mass and moment at density 1 (:func:`link_shapes`: a bar
for collinear features, else their convex polygon); a quasi-static model
replaces them by even ones (:func:`even_inertia`). A P pair slides on a
groove through the slot's centre of gravity (:func:`groove`).

Examples
--------
>>> import numpy as np, pymunk
>>> body = pymunk.Body()
>>> [type(s).__name__ for s in link_shapes(pymunk, body, [np.array([0.0, 0.0]), np.array([2.0, 0.0])], 0.1)]
['Segment']
>>> even_inertia(body, [np.array([0.0, 0.0]), np.array([2.0, 0.0])], 0.1)
>>> body.mass, body.moment, tuple(body.center_of_gravity)
(1.0, 1.0, (1.0, 0.0))
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from topo.model import Mechanism

__all__ = ["reference_geometry", "link_shapes", "even_inertia", "groove"]


def reference_geometry(mechanism: Mechanism) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    """Reference positions of every pin and point: the file's ``at``, taken as written.

    Nothing here comes from a kinematic solution (link ``length`` overrides
    are honoured by :func:`topo.kinematics.lengths.apply_lengths`, which rewrites
    ``at`` to the assembled reference pose before anyone sees it).

    >>> from topo.loader import load
    >>> pins, points = reference_geometry(load("five-bar"))
    >>> pins["E"].tolist(), points["tip"].tolist() == pins["C"].tolist()
    ([4.0, 0.0], True)
    """
    pins = {p: np.asarray(mechanism.pin_position(p), float) for p in mechanism.pins}
    points = {p.name: np.asarray(p.at, float) for p in mechanism.points}
    return pins, points


def groove(pymunk: Any, a: Any, b: Any, axis: tuple[float, float], reach: float) -> Any:
    """The sliding half of a P pair on slot ``a``: a groove through ``a``'s centre of gravity.

    The GearJoint beside it keeps the two links at one relative angle, so
    the pair only asks that *some* point of ``b`` stay on *some* line of
    ``a`` along the axis, and every choice is the same constraint. pymunk
    solves a groove as a point constraint projected onto the groove's normal,
    exact only when its mass tensor has the normal as an eigenvector: with
    the line through ``a``'s centre of gravity and the anchor the point of
    that line nearest ``b``'s, both lever arms lie along the axes of the
    groove and the projection is exact. Drawn through the pin, the lever arms
    were oblique and a slot between two moving links overshot its correction
    each step, a blow-up with full error correction.
    """
    u = np.array(axis, float) / math.hypot(*axis)
    ca = np.asarray(tuple(a.local_to_world(a.center_of_gravity)), float)  # the reference pose: world = body
    cb = np.asarray(tuple(b.local_to_world(b.center_of_gravity)), float)
    anchor = ca + float((cb - ca) @ u) * u
    ends = [tuple(float(v) for v in ca + s * reach * u) for s in (-1.0, 1.0)]
    return pymunk.GrooveJoint(a, b, ends[0], ends[1], tuple(float(v) for v in anchor))


def even_inertia(body: Any, features: list[np.ndarray], least: float) -> None:
    """Unit mass at the centroid of the link's features, its moment their mean square spread.

    A quasi-static model keeps no momentum, so masses only weigh how the
    iterative solver shares each correction among the links; at density 1 a
    ternary plate outweighs a thin bar a thousandfold and the solver's
    sweeps converge slowly or not at all on a stiff loop. Equal masses with
    a radius of gyration of the link's own size keep every link's
    translation and rotation equally weighted at its pairs.
    """
    pts = np.array(features, float).reshape(-1, 2)
    centre = pts.mean(axis=0)
    spread = float(np.mean(np.sum((pts - centre) ** 2, axis=1)))
    body.mass = 1.0
    body.moment = max(spread, least * least)
    body.center_of_gravity = (float(centre[0]), float(centre[1]))


def link_shapes(pymunk: Any, body: Any, features: list[np.ndarray], radius: float) -> list[Any]:
    """Shapes giving a link its mass and moment: a bar, or the polygon of its features."""
    pts = np.unique(np.round(np.array(features, float).reshape(-1, 2), 12), axis=0)
    if len(pts) == 1:
        return [pymunk.Circle(body, 2.0 * radius, tuple(pts[0]))]
    centre = pts.mean(axis=0)
    _, sv, vt = np.linalg.svd(pts - centre)
    if len(pts) == 2 or sv[1] <= 1e-9 * max(sv[0], 1e-300):
        along = (pts - centre) @ vt[0]
        ends = pts[np.argmin(along)], pts[np.argmax(along)]
        return [pymunk.Segment(body, tuple(ends[0]), tuple(ends[1]), radius)]
    return [pymunk.Poly(body, [tuple(p) for p in pts])]
