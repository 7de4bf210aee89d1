"""Walking in pymunk: the floating lizard on a friction floor (topo.physics.locomotion)."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from topo.analysis import assembly_plan
from topo.errors import UnreachableError, UsageError
from topo.kinematics.gaits import generate, interpolate, stance_at
from topo.loader import load
from topo.model import Gait
from topo.physics.locomotion import Floor, body_frame, criteria_failures, walk

LIZARD = load("lizard")
PLAN = assembly_plan(LIZARD)
WALK = LIZARD.gait("walk")
FEET = ("foot_fl", "foot_fr", "foot_rl", "foot_rr")

# Mirror image in the lizard's long axis (x -> -x): left and right swap.
# An R actuator's value is the angle of its crank from its `from` direction;
# mirroring turns a direction a into 180 - a, and the partner's `from` is the
# mirror of this one's (R1, R5: the x axis both; R11 from 180 and R12 from
# R11, i.e. 180), so the partner's value is 180 - v.
ACTUATOR_MIRROR = {"R1": "R5", "R5": "R1", "R11": "R12", "R12": "R11"}
PIN_MIRROR = {"R1": "R5", "R2": "R4", "R3": "R3", "R6": "R7", "R8": "R9", "R10": "R13", "R11": "R12",
              "R14": "R15", "R16": "R16"}
PIN_MIRROR |= {v: k for k, v in PIN_MIRROR.items()}
FOOT_MIRROR = {"foot_fl": "foot_fr", "foot_fr": "foot_fl", "foot_rl": "foot_rr", "foot_rr": "foot_rl"}


def mirrored(frame):
    return {ACTUATOR_MIRROR[a]: 180.0 - v for a, v in frame.items()}


def mirror_gait(gait: Gait) -> Gait:
    contacts = tuple(tuple(FOOT_MIRROR[f] for f in stance) for stance in gait.contacts)
    return Gait(gait.name + "-mirrored", gait.period, tuple(mirrored(f) for f in gait.frames), contacts)


@pytest.fixture(scope="module")
def walked():
    return walk(LIZARD, "walk")


def test_the_mirror_map_gives_the_mirror_image_pose():
    rng = np.random.default_rng(7)
    lo, hi = np.array([45, 20, 20, 45]), np.array([160, 135, 135, 160])
    values = lo + (hi - lo) * rng.random((400, 4))
    inputs = {a: values[:, i] for i, a in enumerate(PLAN.actuators)}
    sol = PLAN.solve(inputs)
    image = PLAN.solve(mirrored(inputs))
    ok = sol.reachable
    assert ok.sum() > 100 and np.array_equal(image.reachable, ok)
    for pin, partner in PIN_MIRROR.items():
        np.testing.assert_allclose(image.joints[partner][ok], sol.joints[pin][ok] * [-1.0, 1.0], atol=1e-9)
    for foot, partner in FOOT_MIRROR.items():
        np.testing.assert_allclose(image.points[partner][ok], sol.points[foot][ok] * [-1.0, 1.0], atol=1e-9)


def test_body_frame_of_the_lizard():
    frame = body_frame(LIZARD)
    assert frame.link == "body" and frame.pivots == ("R1", "R5", "R11", "R12")
    assert frame.origin == (0.0, -3.0) and frame.length == 6.0   # front servo pivots to rear ones
    assert body_frame(LIZARD, 8.0).length == 8.0
    with pytest.raises(UsageError, match="body length"):
        body_frame(load("five-bar"))                            # its two pivots lie along x


@pytest.mark.slow
def test_the_walk_gait_moves_the_lizard_forward(walked):
    assert walked.cycles == 6 and walked.steps == 6 * 480
    assert walked.distance_per_cycle >= 0.25 * walked.frame.length
    assert abs(walked.drift_per_cycle) < 5.0
    assert criteria_failures(walked) == []
    cycles = walked.per_cycle()
    assert np.all(cycles["forward"] > 0.25 * walked.frame.length)
    # After the first cycle (from rest) every cycle is the same: a periodic walk.
    np.testing.assert_allclose(cycles["forward"][2:], cycles["forward"][1], rtol=1e-3)
    # The feet are on the floor where the schedule says, every one of them in turn.
    downs = [(f, t) for f, t, _, _ in walked.touchdowns]
    assert {f for f, _ in downs} == set(FEET)
    assert all(f in stance_at(WALK, t) for f, t in downs)


@pytest.mark.slow
def test_a_gait_with_every_foot_always_in_stance_does_not_move_the_body():
    # topo gait's default: front against rear, one stroke out and back. With the
    # diagonal schedule the feet change over and it creeps forward; with every
    # foot on the floor all the time nothing breaks the symmetry of the stroke.
    sway = generate(LIZARD, "sway", frames=8)
    stepping = walk(LIZARD, sway, cycles=4)
    planted = walk(LIZARD, replace(sway, contacts=(FEET,) * 8), cycles=4)
    assert stepping.distance_per_cycle > 0.1
    assert abs(planted.distance_per_cycle) < 0.1 * stepping.distance_per_cycle
    assert abs(planted.lateral_per_cycle) < 0.01 and abs(planted.drift_per_cycle) < 0.05
    assert {f for f, _, _, _ in planted.touchdowns} == set(FEET) and len(planted.touchdowns) == 4


@pytest.mark.slow
def test_lifting_the_feet_is_what_makes_the_walk_go(walked):
    # The walk's own frames with every foot down: the four feet slide against each
    # other (Coulomb friction: the slip goes where it dissipates least, which lets
    # a stroke that does not retrace itself creep), far more than they slip when
    # the walk lifts them, and the body gets less than half as far.
    planted = walk(LIZARD, replace(WALK, contacts=(FEET,) * len(WALK.frames)), cycles=3)
    assert planted.slip_per_cycle > 5 * walked.slip_per_cycle
    assert abs(planted.distance_per_cycle) < 0.5 * walked.distance_per_cycle


def test_a_gait_that_does_not_move_does_not_slip():
    still = Gait("still", 2.0, (dict(PLAN.reference_inputs),) * 4, WALK.contacts)
    run = walk(LIZARD, still, cycles=2)
    assert np.max(np.abs(run.path - run.path[0])) < 1e-9
    assert run.slip[-1].max() < 1e-9


@pytest.mark.slow
def test_the_slip_is_at_least_the_change_of_distance_between_the_stance_feet():
    # Two feet held to the floor cannot change their distance without slipping:
    # over a stance the pair slips at least the total variation of that distance.
    run = walk(LIZARD, "walk", cycles=2, poses_per_cycle=480)
    assert len(run.poses) == run.steps + 1
    bound = 0.0
    for j in range(run.steps):
        stance = run.stances[j + 1]              # the feet held during the step to pose j + 1
        assert len(stance) == 2
        a, b = stance
        d = [math.dist(run.poses[i][a], run.poses[i][b]) for i in (j, j + 1)]
        bound += abs(d[1] - d[0])
    assert bound > 0.5
    assert run.slip[-1].sum() >= bound - 1e-9
    # The kinematics, without physics, give nearly the same variation per cycle.
    t = run.times[480:]
    sol = PLAN.solve(interpolate(WALK, PLAN.actuators, t))
    kinematic = sum(abs(np.linalg.norm(np.subtract(*(sol.points[f][k + 1] for f in stance_at(WALK, t[k]))))
                        - np.linalg.norm(np.subtract(*(sol.points[f][k] for f in stance_at(WALK, t[k])))))
                    for k in range(len(t) - 1))
    assert run.per_cycle()["slip"][1] == pytest.approx(kinematic, rel=0.1)
    assert run.slip_per_cycle == pytest.approx(sum(run.slip_per_foot().values()))


@pytest.mark.slow
def test_the_mirrored_gait_drifts_the_mirrored_way():
    # A gait that favours the left: the right actuators take 85 % strides about
    # their centres, so the lizard turns.
    centre = {"R5": 62.0, "R12": 133.0}
    lopsided = Gait("lopsided", WALK.period,
                    tuple({a: centre[a] + 0.85 * (v - centre[a]) if a in centre else v for a, v in f.items()}
                          for f in WALK.frames), WALK.contacts)
    run, image = walk(LIZARD, lopsided, cycles=3), walk(LIZARD, mirror_gait(lopsided), cycles=3)
    assert abs(run.drift_per_cycle) > 1.0 and abs(run.lateral_per_cycle) > 0.05
    assert image.drift_per_cycle == pytest.approx(-run.drift_per_cycle, rel=0.02)
    assert image.lateral_per_cycle == pytest.approx(-run.lateral_per_cycle, abs=0.01)
    assert image.distance_per_cycle == pytest.approx(run.distance_per_cycle, rel=0.02)
    # The whole path is the mirror image: x and the heading change sign.
    reach = float(np.max(np.hypot(*(run.path[:, :2] - run.path[0, :2]).T)))
    np.testing.assert_allclose(image.path[:, 0], -run.path[:, 0], atol=0.005 * reach)
    np.testing.assert_allclose(image.path[:, 1], run.path[:, 1], atol=0.005 * reach)
    np.testing.assert_allclose(image.path[:, 2], -run.path[:, 2], atol=1e-3)


def test_the_walk_does_not_depend_on_the_mass(walked):
    # Inertia and friction both scale with the mass (the servos have no torque limit).
    heavy = walk(LIZARD, "walk", cycles=3, floor=Floor(mass=2.5))
    np.testing.assert_allclose(heavy.path, walked.path[: heavy.steps + 1], atol=1e-6)


def test_on_a_frictionless_floor_the_lizard_stays_put(walked):
    # Nothing outside pushes it: its centre of mass stays where it was, and the
    # body only rocks about it.
    ice = walk(LIZARD, "walk", cycles=3, floor=Floor(friction=1e-6))
    assert abs(ice.distance_per_cycle) < 0.01 * walked.distance_per_cycle
    assert ice.slip_per_cycle > 3 * walked.slip_per_cycle


@pytest.mark.slow
def test_the_simulation_is_deterministic(walked):
    again = walk(LIZARD, "walk")
    assert np.array_equal(again.path, walked.path) and np.array_equal(again.slip, walked.slip)
    assert again.to_dict() == walked.to_dict()


def test_report_keys_and_criteria(walked):
    report = walked.to_dict()
    assert report["floor"] == {"friction": 0.5, "mass": 0.25, "gravity": 9.81,
                               "friction_force": pytest.approx(0.5 * 0.25 * 9.81)}
    assert report["body"]["length"] == 6.0 and report["averaged_over"] == [2, 6]
    assert report["criteria"] == {"min_distance": 1.5, "max_drift": 5.0} and report["passed"] is True
    assert [c["cycle"] for c in report["per_cycle"]] == [1, 2, 3, 4, 5, 6]
    assert report["distance_per_cycle"] == pytest.approx(np.mean([c["forward"] for c in report["per_cycle"][1:]]))
    far = criteria_failures(walked, min_distance=100.0)
    assert len(far) == 1 and "less than 100 cm" in far[0]
    straight = criteria_failures(walked, max_drift=1e-12)
    assert len(straight) == 1 and "degrees per cycle" in straight[0]


def test_bad_walks_are_refused():
    with pytest.raises(UsageError, match="no contacts"):
        walk(LIZARD, replace(WALK, contacts=None))
    with pytest.raises(UsageError, match="at least 2 cycles"):
        walk(LIZARD, "walk", cycles=1)
    with pytest.raises(UsageError, match="no gait 'run'"):
        walk(LIZARD, "run")
    with pytest.raises(UsageError, match="time step"):
        walk(LIZARD, "walk", dt=1.0)
    with pytest.raises(UsageError, match="friction"):
        Floor(friction=0.0)
    with pytest.raises(UsageError, match="mass"):
        Floor(mass=math.nan)
    unreachable = Gait("bad", 2.0, ({"R1": 110.0, "R5": 70.0, "R11": 70.0, "R12": 110.0},
                                    {"R1": 160.0, "R5": 0.0, "R11": 70.0, "R12": 110.0}), (FEET[:2], FEET[2:]))
    with pytest.raises(UnreachableError):
        walk(LIZARD, unreachable)
