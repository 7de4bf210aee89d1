"""Facts the model owns: its size, positions by name, name lookups, its value semantics."""

from __future__ import annotations

import math

import pytest

from topo.analysis import assembly_plan
from topo.errors import UnknownNameError, UsageError
from topo.loader import load
from topo.physics.simulation import Simulation
from topo.structure.mobility import Kinematics


def test_one_size_everywhere():
    # the Jansen leg's points reach beyond its joints: joints alone, or the largest extent, measure less
    m = load("jansen-leg")
    xy = [j.at for j in m.joints] + [p.at for p in m.points]
    xs, ys = [p[0] for p in xy], [p[1] for p in xy]
    diagonal = math.hypot(max(xs) - min(xs), max(ys) - min(ys))
    assert m.size == pytest.approx(diagonal) == pytest.approx(152.3127, abs=1e-4)
    assert assembly_plan(m).scale == m.size
    assert Kinematics.build(m).scale == m.size
    assert Simulation(m).scale == m.size


def test_positions_by_name(lizard):
    m = lizard
    assert m.position("R3") == m.pin_position("R3") == m.joint("R3").at
    assert m.position("foot_fl") == m.point("foot_fl").at
    with pytest.raises(UnknownNameError, match="no pin or point 'nose'"):
        m.position("nose")


@pytest.mark.parametrize("kind, lookup", [
    ("link", "link"), ("pair", "joint"), ("point", "point"), ("actuator", "actuator"), ("gait", "gait"),
    ("pin", "pin_position"), ("pin", "pin_links"),
])
def test_every_name_lookup_raises_the_one_lookup_error(lizard, kind, lookup):
    m = lizard
    with pytest.raises(UnknownNameError) as info:
        getattr(m, lookup)("nonesuch")
    error = info.value
    assert isinstance(error, LookupError) and isinstance(error, UsageError) and error.exit_status == 2
    assert str(error).startswith(f"lizard has no {kind} 'nonesuch' ({kind}s: ")
    assert error.kind == kind and error.name == "nonesuch" and error.known


def test_the_gait_message_names_the_gaits(lizard):
    with pytest.raises(UnknownNameError, match=r"lizard has no gait 'run' \(gaits: walk\)"):
        lizard.gait("run")
    with pytest.raises(UnknownNameError, match=r"five-bar has no gait 'run' \(gaits: none\)"):
        load("five-bar").gait("run")
