"""``length:`` overrides: the reference pose is re-assembled when the file is loaded."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from topo.analysis import assembly_plan
from topo.errors import MechanismFileError
from topo.loader import load, load_text

FIVE_BAR = Path(load("five-bar").source).read_text()


def _with(text: str, link: str, length: float) -> str:
    return text.replace(f"  {link}: {{}}", f"  {link}: {{length: {length}}}", 1)


def test_a_coupler_override_assembles_with_the_new_length():
    drawn = load("five-bar")
    m = load_text(_with(FIVE_BAR, "coupler_a", 3.4), "five-bar-long.yaml")
    at = {j.pin: np.array(j.at) for j in m.joints}
    assert math.dist(at["B"], at["C"]) == pytest.approx(3.4, abs=1e-12)
    # the other links keep their drawn lengths, the fixed pivots and the crank tips do not move
    for p, q in (("A", "B"), ("C", "D"), ("D", "E"), ("A", "E")):
        assert math.dist(at[p], at[q]) == pytest.approx(math.dist(drawn.joint(p).at, drawn.joint(q).at), abs=1e-12)
    for pin in "ABDE":
        assert at[pin] == pytest.approx(drawn.joint(pin).at, abs=1e-12)
    # the drawn mode is kept (apex left of B -> D, away from the ground) and the actuators' values
    b, c, d = at["B"], at["C"], at["D"]
    assert (d - b)[0] * (c - b)[1] - (d - b)[1] * (c - b)[0] > 0
    assert assembly_plan(m).reference_inputs == pytest.approx({"A": 110.0, "E": 70.0})
    # the point on coupler_b keeps its coordinates in the frame of that link's first two joints (C, D)
    tip = np.array(m.point("tip").at)
    assert tip == pytest.approx(c, abs=1e-12)          # drawn at C, so it stays at C


def test_a_point_keeps_its_frame_coordinates():
    text = _with(FIVE_BAR, "coupler_b", 3.5).replace(
        "  tip: {link: coupler_b, at: [2.0, 3.2195075268997657]}",
        "  tip: {link: coupler_b, at: [3.0, 3.0]}")
    drawn, m = load_text(text.replace("{length: 3.5}", "{}")), load_text(text)

    def frame(mech):
        c, d, p = (np.array(x) for x in (mech.joint("C").at, mech.joint("D").at, mech.point("tip").at))
        e = (d - c) / np.linalg.norm(d - c)
        return np.array([np.dot(p - c, e), e[0] * (p - c)[1] - e[1] * (p - c)[0]])

    assert math.dist(m.joint("C").at, m.joint("D").at) == pytest.approx(3.5, abs=1e-12)
    assert frame(m) == pytest.approx(frame(drawn), abs=1e-12)


def test_the_override_is_the_reference_pose_everywhere(run_cli, tmp_path):
    path = tmp_path / "long.yaml"
    path.write_text(_with(FIVE_BAR, "crank_b", 2.4))
    status, out, err = run_cli("analyze", str(path), "--json")
    assert status == 0, err
    solution = json.loads(out)["solution"]
    d, e = np.array(solution["joints"]["D"]), np.array(solution["joints"]["E"])
    assert np.linalg.norm(d - e) == pytest.approx(2.4, abs=1e-9)
    assert solution["max_residual"] < 1e-9
    status, out, _ = run_cli("solve", str(path), "--set", "E=60", "--json")
    pose = json.loads(out)
    d = np.array(pose["joints"]["D"])
    assert status == 0
    assert d == pytest.approx([4 + 2.4 * math.cos(math.radians(60)), 2.4 * math.sin(math.radians(60))], abs=1e-9)


def test_an_override_that_cannot_close_is_a_located_file_error(run_cli, tmp_path):
    text = _with(FIVE_BAR, "coupler_a", 0.5)
    with pytest.raises(MechanismFileError) as info:
        load_text(text, "short.yaml")
    [problem] = info.value.problems
    line = next(i for i, l in enumerate(text.splitlines(), 1) if l.startswith("  coupler_a:"))
    assert (problem.file, problem.line) == ("short.yaml", line)
    assert "coupler_a" in str(problem) or "L1" in problem.message
    assert "cannot be assembled" in problem.message and "from closing" in problem.message
    path = tmp_path / "short.yaml"
    path.write_text(text)
    status, out, err = run_cli("analyze", str(path))
    assert status == 2 and out == "" and f"short.yaml:{line}:" in err


def test_overrides_on_a_ternary_link_are_still_refused(lizard):
    text = Path(lizard.source).read_text().replace("  a: {}", "  a: {length: 2}", 1)
    with pytest.raises(MechanismFileError, match="only for binary links"):
        load_text(text)
