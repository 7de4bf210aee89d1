"""The bundled walkers walk forward seen from the side, by the stroke their kinematics predict."""

import numpy as np
import pytest

from topo.analysis import assembly_plan
from topo.kinematics.gaits import interpolate
from topo.loader import load
from topo.physics.sideview import format_side_walk, kinematic_stroke, side_failures, walk_side


@pytest.fixture(scope="module")
def klann_walk():
    return walk_side(load("klann-walker"), "walk", cycles=3)


@pytest.mark.slow
def test_the_klann_walker_walks_forward(klann_walk):
    run = klann_walk
    print(format_side_walk(run))
    assert not side_failures(run)
    assert run.distance_per_cycle > 2.0 * run.frame.length  # 11 cm between its outer rocker axles
    assert 0.8 < run.stroke_ratio < 1.2
    assert run.pitch_max < 5.0
    assert run.slip_per_cycle < 0.7 * run.distance_per_cycle
    assert all(0.3 < d < 0.9 for d in run.duty().values())  # a Klann foot stands a little over half the turn
    # the crank turned monotonically: one counter-clockwise turn per cycle
    values = interpolate(load("klann-walker").gait("walk"), ["shaft"], run.times)["shaft"]
    assert np.all(np.diff(values) > 0) and values[-1] - values[0] == pytest.approx(3 * 360.0)


def test_klann_walker_legs_stand_in_front_of_and_behind_the_shaft():
    m = load("klann-walker")
    plan = assembly_plan(m)
    t = np.linspace(0.0, 2.0, 361)
    sol = plan.solve(interpolate(m.gait("walk"), ["shaft"], t), path=True)
    assert sol.reachable.all()
    y = {f: np.asarray(sol.points[f])[:, 1] for f in ("r0.foot", "r1.foot", "f0.foot", "f1.foot")}
    x = {f: np.asarray(sol.points[f])[:, 0] for f in y}
    low = min(v.min() for v in y.values()) + 0.1 * max(np.ptp(v) for v in y.values())
    shaft = m.pin_position("shaft")[0]
    for side in (("r0.foot", "r1.foot"), ("f0.foot", "f1.foot")):
        down = np.any([y[f] <= low for f in side], axis=0)
        assert down.all(), side  # some foot of each side on the floor at every crank angle
        assert all(np.all(np.sign(x[f] - shaft) == np.sign(x[side[0]][0] - shaft)) for f in side)


def test_the_kinematic_stroke_counts_each_stance_once():
    m = load("klann-walker")
    gait = m.gait("walk")
    assert kinematic_stroke(m, gait, samples=1440) == pytest.approx(kinematic_stroke(m, gait), rel=0.01)
