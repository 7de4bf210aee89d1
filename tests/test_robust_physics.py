"""The physics check on generated mechanisms whose kinematics is right (issue 12).

Each case is a seed of the corpus generator (:mod:`corpus`) on which the
pymunk model used to disagree with correct kinematics: the simulation was at
fault, and these tests hold it to the kinematic answer.
"""

from __future__ import annotations

import pymunk
import pytest
from corpus import case

from topo.analysis import assembly_plan
from topo.errors import UsageError
from topo.loader import load, load_text
from topo.model import JointKind
from topo.physics.check import check
from topo.physics.simulation import SETTLE_CLOSURE, Simulation


def _mechanism(seed: int):
    c = case(seed)
    return load_text(c.text, f"{c.doc['name']}.yaml")


def _slides_between_moving_links(m) -> bool:
    return any(j.kind is JointKind.P and m.ground not in j.links for j in m.joints)


@pytest.mark.slow
@pytest.mark.parametrize("seed", [24, 76, 92])
def test_generated_dyads_agree_with_the_kinematics(seed):
    """24 and 76: P pairs between two moving links (the groove overshot its correction and the
    model blew up); 92: a rigid RPR dyad on two ground pivots (jammed, a pivot 0.15 apart)."""
    m = _mechanism(seed)
    assert _slides_between_moving_links(m)
    report = check(m, poses=3, plan=assembly_plan(m))
    assert len(report.poses) == 3
    assert all(p.settled for p in report.poses), [p.steps for p in report.poses]
    assert report.passed and report.relative < 1e-9, report.relative


def test_a_jammed_model_is_not_settled():
    """A model standing still with a pivot pulled apart is not at rest in a pose of the mechanism."""
    m = load("five-bar")
    sim = Simulation(m)
    assert sim.constraint_error() < 1e-12 * sim.scale
    assert sim.settle() < 2000  # the drawn pose settles at once
    link = next(n for n, b in sim.bodies.items() if b.body_type == pymunk.Body.DYNAMIC)
    body = sim.bodies[link]
    gap = 3e-3 * sim.scale
    body.position = (body.position.x + gap, body.position.y)
    body.position_func = lambda *_: None  # stuck: pymunk never moves it again
    assert sim.constraint_error() == pytest.approx(gap, rel=1e-9)
    assert sim.settle(max_steps=50) == 50  # the rest comes to a stop, yet not settled
    assert sim.constraint_error() > 1e3 * SETTLE_CLOSURE * sim.scale


def test_an_under_actuated_mechanism_is_refused():
    """Seed 148: F = 2 with one actuator, a four-bar left free: nothing to compare the physics with."""
    m = _mechanism(148)
    with pytest.raises(UsageError, match="do not determine") as err:
        check(m, poses=2, plan=assembly_plan(m))
    assert err.value.exit_status == 2
