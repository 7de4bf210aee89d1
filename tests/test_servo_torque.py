"""hardware.torque_nm: loaded, validated with a located error."""

from __future__ import annotations

from pathlib import Path

import pytest

import topo
from topo.errors import MechanismFileError


def _lizard_text():
    return Path(topo.load("lizard").source).read_text()


def test_torque_nm_is_loaded():
    text = _lizard_text().replace("R1:  {channel: 0, pin: 3}", "R1:  {channel: 0, pin: 3, torque_nm: 0.18}")
    lizard = topo.load_text(text)
    assert lizard.hardware_for("R1").torque_nm == 0.18
    assert lizard.hardware_for("R5").torque_nm is None


@pytest.mark.parametrize("value", ["0", "-0.2", "strong"])
def test_torque_nm_must_be_a_positive_number(value):
    text = _lizard_text().replace("R5:  {channel: 1, pin: 5}", f"R5:  {{channel: 1, pin: 5, torque_nm: {value}}}")
    with pytest.raises(MechanismFileError) as info:
        topo.load_text(text, "lizard.yaml")
    (problem,) = info.value.problems
    assert "torque_nm" in problem.message and problem.file == "lizard.yaml"
    line = next(i for i, l in enumerate(text.splitlines(), 1) if "torque_nm" in l)
    assert problem.line == line
