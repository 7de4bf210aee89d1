"""The simulation's batched read-back against pymunk's own per-body transforms, on the lizard's gait."""

from __future__ import annotations

import numpy as np
import pytest

from topo.analysis import assembly_plan
from topo.loader import load
from topo.physics.check import gait_solution
from topo.physics.simulation import Simulation

pytest.importorskip("pymunk")


def _per_body_reads(sim: Simulation, inputs: dict[str, np.ndarray]) -> np.ndarray:
    """Step along ``inputs`` one sample at a time, reading each probe with ``Body.local_to_world``."""
    names = list(inputs)
    out = []
    for i in range(len(inputs[names[0]])):
        sim.step({a: float(inputs[a][i]) for a in names})
        out.append([tuple(sim.bodies[p.link].local_to_world(p.local)) for p in sim.probes])
    return np.array(out, float)


@pytest.mark.parametrize("driver", ["kinematic", "servo"])
def test_gait_trajectory_read_in_batch_equals_per_body_reads(driver):
    lizard = load("lizard")
    plan = assembly_plan(lizard)
    times = np.arange(1, 121) / 240.0  # half a second of the walk gait
    _, inputs, _ = gait_solution(lizard, plan, "walk", times)
    batched = Simulation(lizard, plan, driver=driver).drive(inputs)
    reference = _per_body_reads(Simulation(lizard, plan, driver=driver), inputs)
    assert batched.shape == reference.shape == (120, len(Simulation(lizard, plan).probes), 2)
    # the legs move: a trajectory that stood still would compare equal trivially
    assert np.ptp(reference[:, :, 0], axis=0).max() > 0.01 * lizard.size
    np.testing.assert_allclose(batched, reference, rtol=0, atol=1e-12 * lizard.size)


def test_read_matches_the_last_recorded_step():
    lizard = load("lizard")
    sim = Simulation(lizard)
    path = {"R1": np.linspace(110.0, 125.0, 30), "R12": np.linspace(110.0, 95.0, 30)}
    recorded = sim.drive(path)
    np.testing.assert_array_equal(sim.read(), recorded[-1])
    assert sim.drive(path, record=False) is None
    positions = sim.positions()
    assert set(positions) == set(sim.names)
