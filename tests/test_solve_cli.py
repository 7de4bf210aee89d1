"""``topo solve``: positions, defaults said out loud, exit statuses 2 and 3."""

from __future__ import annotations

import json

import numpy as np
import pytest
from conftest import BUNDLED

from topo.analysis import assembly_plan, solve_pose
from topo.loader import load


@pytest.mark.slow
@pytest.mark.parametrize("name", BUNDLED)
def test_json_is_the_solution_object_at_the_reference(name, run_cli):
    m = load(name)
    status, out, err = run_cli("solve", name, "--json")
    assert status == 0 and err == ""
    pose = json.loads(out)
    assert set(pose) >= {"inputs", "joints", "points", "max_residual"}
    assert pose["inputs"] == pytest.approx(assembly_plan(m).reference_inputs)
    for joint in m.joints:
        assert pose["joints"][joint.pin] == pytest.approx(list(joint.at), abs=1e-9)


def test_text_names_the_actuators_kept_at_reference(lizard, run_cli):
    status, out, _ = run_cli("solve", "lizard", "--set", "R1=100", "--set", "R12=120")
    assert status == 0
    assert "R1 = 100," in out and "R5 = 70 (reference)" in out
    assert "kept at the reference value: R5, R11" in out
    expected = solve_pose(lizard, {"R1": 100.0, "R12": 120.0}).joints["R3"][0]
    line = next(l for l in out.splitlines() if l.strip().startswith("R3 "))
    assert [float(v) for v in line.split()[1:]] == pytest.approx(list(expected), abs=1e-6)


def test_json_values_follow_the_settings(run_cli):
    status, out, _ = run_cli("solve", "five-bar", "--set", "A=150", "--set", "E=84.974928", "--json")
    pose = json.loads(out)
    assert status == 0
    # seed-math table 1.4, case C5 (near-singular), sigma = +1
    assert pose["joints"]["C"] == pytest.approx([1.192885, 1.666897], abs=2e-6)
    assert pose["joints"]["D"] == pytest.approx([4.175183, 1.992313], abs=2e-6)
    assert pose["max_residual"] < 1e-9


def test_numeric_solver_on_request(run_cli):
    status, out, _ = run_cli("solve", "five-bar", "--set", "A=100", "--solver", "newton", "--json")
    auto = json.loads(run_cli("solve", "five-bar", "--set", "A=100", "--json")[1])
    pose = json.loads(out)
    assert status == 0 and pose["loops"]["L1"]["solver"] == "newton"
    assert np.allclose(pose["joints"]["C"], auto["joints"]["C"], atol=1e-9)


def test_unreachable_exits_3_naming_the_loop_and_the_gap(run_cli):
    status, out, err = run_cli("solve", "five-bar", "--set", "A=160", "--set", "E=0")
    assert status == 3 and out == ""
    assert err.startswith("topo: error: loop L1")
    assert "1.90902 cm from closing" in err      # seed-math C9: d = 7.909022 > 6


@pytest.mark.parametrize("argv, message", [
    (("--set", "Z=10"), "'Z' is not an actuator"),
    (("--set", "A=ten"), "is not a number"),
    (("--set", "A"), "expected JOINT=VALUE"),
    (("--set", "A=nan"), "finite"),
    (("--set", "A=170"), "outside its range [45, 160]"),
    (("--set", "A=100", "--set", "A=110"), "given twice"),
    (("--solver", "magic"), "--solver: unknown solver 'magic' (solvers: auto, "),
])
def test_bad_settings_exit_2(run_cli, argv, message):
    status, out, err = run_cli("solve", "five-bar", *argv)
    assert status == 2 and out == ""
    assert message in err and err.startswith("topo: error: ")
    assert "Traceback" not in err


@pytest.mark.slow
def test_console_script(tmp_path):
    import subprocess

    result = subprocess.run(["topo", "solve", "four-bar", "--set", "A=30", "--json"], capture_output=True,
                            text=True, timeout=60)
    assert result.returncode == 0, result.stderr
    pose = json.loads(result.stdout)
    b = pose["joints"]["B"]
    assert b == pytest.approx([1.5 * np.cos(np.radians(30)), 1.5 * np.sin(np.radians(30))], abs=1e-9)
