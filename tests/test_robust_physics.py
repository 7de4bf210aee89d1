"""The physics check on generated mechanisms whose kinematics is right (issue 12).

Each case is a seed of the corpus generator (:mod:`corpus`) on which the
pymunk model used to disagree with correct kinematics: the simulation was at
fault, and these tests hold it to the kinematic answer.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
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


PHYSICS = Path(__file__).parent / "data" / "physics"


@pytest.mark.parametrize("seed", [pytest.param(s, marks=pytest.mark.slow) if s != 480 else s
                                  for s in (480, 1500, 188, 1100, 1860)])
def test_generated_mechanisms_near_singularities_agree_with_the_kinematics(seed):
    """The corpus cases whose check failed on correct kinematics (each file says why): rigid
    groups are one body, each step's solve sees the next step's motion, the solver's iterations
    rise where the pairs close slowly, poses keep a margin to singularity, and each pose is
    compared with the kinematics along the route the simulation was driven."""
    path = PHYSICS / f"corpus-{seed}.yaml"
    m = load(str(path))
    plan = assembly_plan(m)
    report = check(m, poses=2, plan=plan)
    assert len(report.poses) == 2
    assert all(p.settled for p in report.poses), [p.steps for p in report.poses]
    assert report.passed and report.relative < 1e-9, report.relative
    # the second pose moved the mechanism (not the reference checked twice)
    moved = max(abs(report.poses[1].inputs[a] - plan.reference_inputs[a]) for a in plan.actuators)
    assert moved > 1.0 if m.joint(plan.actuators[0]).kind is JointKind.R else moved > 1e-3 * m.size


@pytest.mark.parametrize("seed, groups", [
    (480, [{"c1", "l2", "l3", "l6", "l7"}]),                     # triangles on the crank
    (1100, [{"l2", "l3"}]),                                      # two links pinned together twice
    (1860, [{"ground", "T2", "l3", "l4", "l5"}, {"c1", "T6", "l7", "l8", "l9"}]),  # a triad on ground pivots
])
def test_rigid_groups_stay_rigid_in_the_kinematic_solution(seed, groups):
    """The groups found at the reference pose (from the pairs' velocity constraints) keep their
    shape at every pose the kinematics solves: each link of a group turns by the same angle and
    carries the group's pins to the same place as the group's first link would."""
    from topo.physics.bodies import rigid_groups

    m = load(str(PHYSICS / f"corpus-{seed}.yaml"))
    found = rigid_groups(m)
    merged: dict[str, set[str]] = {}
    for link, head in found.items():
        merged.setdefault(head, set()).add(link)
    assert sorted(map(sorted, (g for g in merged.values() if len(g) > 1))) == sorted(map(sorted, groups))
    plan = assembly_plan(m)
    a = plan.actuators[0]
    span = 20.0 if m.joint(a).kind is JointKind.R else 0.05 * m.size
    sol = plan.solve({a: plan.reference_inputs[a] + np.linspace(-span, span, 9)})
    ok = np.asarray(sol.reachable, bool)
    assert ok.sum() >= 3
    for group in groups:
        angles = np.array([sol.angles[link][ok] for link in sorted(group)])
        assert np.ptp(angles, axis=0).max() < 1e-9
    if any("ground" in g for g in groups):
        ground = next(g for g in groups if "ground" in g)
        assert max(np.abs(sol.angles[link][ok]).max() for link in ground) < 1e-9


def test_a_drive_from_rest_follows_from_its_first_sample():
    """The step before a path primes the passive links with its first motion: driven from rest
    along 1-degree steps, the four-bar's passive joints are within a second-order error of the
    kinematics at every sample, the first included (they trailed by a whole step before)."""
    from topo.physics.check import deviations

    m = load("four-bar")
    plan = assembly_plan(m)
    sim = Simulation(m, plan)
    a = plan.actuators[0]
    path = {a: plan.reference_inputs[a] + np.arange(1, 21, dtype=float)}
    probes = sim.drive(path)
    dist = deviations(sim, probes, plan.solve(path, path=True)).max(axis=1)
    step = np.radians(1.0) * sim.scale                             # how far one step moves a joint at most
    assert dist.max() < 0.05 * step, dist
    assert dist[0] < 0.05 * step


def _link_motion(m, sol, ok, link):
    """Rotation (radians) and translation of ``link``'s body frame at the rows ``ok``, shape (S, 3)."""
    if link == m.ground:
        return np.zeros((int(ok.sum()), 3))
    theta = sol.angles[link][ok]
    pin = next(j.pin for j in m.joints if j.kind is JointKind.R and link in j.links)
    p0 = np.asarray(m.pin_position(pin), float)
    p = np.asarray(sol.joints[pin], float)[ok]
    c, s = np.cos(theta), np.sin(theta)
    t = p - np.column_stack([c * p0[0] - s * p0[1], s * p0[0] + c * p0[1]])
    return np.column_stack([theta * m.size, t])


@pytest.mark.parametrize("name", ["klann-walker", "corpus:275"])
def test_links_that_only_happen_to_move_alike_are_not_one_body(name):
    """At the reference of the Klann walker the mirrored legs' connecting rods move alike (the
    crank at a dead centre); a slider-crank drawn at its dead centre has its slider at rest (275).
    The twists at one pose merge them; the pairs among them alone do not hold them rigid, so they stay apart,
    and the kinematics indeed moves them relative to each other."""
    from topo.physics.bodies import _twist_partition, rigid_groups

    m = _mechanism(int(name.split(":")[1])) if name.startswith("corpus:") else load(name)
    first = [c for c in _twist_partition(m, [link.name for link in m.links], m.ground) if len(c) > 1]
    assert first  # the first-order test alone is fooled here
    assert len(set(rigid_groups(m).values())) == len(m.links)
    plan = assembly_plan(m)
    a = plan.actuators[0]
    span = 20.0 if m.joint(a).kind is JointKind.R else 0.05 * m.size
    sol = plan.solve({a: plan.reference_inputs[a] + np.linspace(-span, span, 9)}, path=True)
    ok = np.asarray(sol.reachable, bool)
    assert ok.sum() >= 3
    for merged in first:
        motion = {link: _link_motion(m, sol, ok, link) for link in merged}
        relative = [np.ptp(motion[link] - motion[merged[0]], axis=0).max() for link in merged[1:]]
        assert min(relative) > 1e-3 * m.size, relative
