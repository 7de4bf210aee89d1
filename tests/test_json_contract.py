"""Every ``--json`` output carries the keys of the contract (docs/mechanism-format.md, sections 3 and 4)."""

from __future__ import annotations

import json

import pytest

from mechanisms import bundled_names
from topo.loader import load


def run_json(run_cli, *argv):
    status, out, err = run_cli(*argv, "--json")
    assert status == 0, err
    return json.loads(out)


@pytest.mark.slow
@pytest.mark.parametrize("name", bundled_names())
def test_analyze_keys(run_cli, name):
    report = run_json(run_cli, "analyze", name)
    mech = load(name)
    assert {"name", "counts", "loops", "dof", "poc", "driving", "inactive", "solution", "warnings"} <= set(report)
    assert set(report["counts"]) == {"links", "joints", "loops"}
    for loop in report["loops"]:
        assert {"id", "links", "joints", "kind", "xi"} <= set(loop)
    assert {"grubler", "poc", "numeric"} <= set(report["dof"])
    for branch in report["poc"]["branches"]:
        assert {"joints", "set", "dim"} <= set(branch) and branch["set"].startswith("t^")
    assert ("platform" in report["poc"]) == (mech.output is not None)
    assert {"joints", "source", "valid", "f_star"} <= set(report["driving"])
    assert report["driving"]["source"] == ("declared" if mech.actuators else "auto")
    if not report["driving"]["valid"]:
        assert report["driving"]["reason"]
    solution = report["solution"]
    assert {"inputs", "joints", "points", "max_residual"} <= set(solution)
    assert set(solution["joints"]) == set(mech.pins) and set(solution["points"]) == {p.name for p in mech.points}


def test_solve_prints_the_solution_object_alone(run_cli):
    solution = run_json(run_cli, "solve", "five-bar", "--set", "A=100", "--set", "E=60")
    assert {"inputs", "joints", "points", "max_residual"} <= set(solution)
    assert solution["inputs"] == {"A": 100.0, "E": 60.0}
    analyzed = run_json(run_cli, "analyze", "five-bar")["solution"]
    # the same object (analyze may add whether it was solved); solve adds the margins of spec 6
    assert "margins" in solution
    assert set(solution) - {"margins"} <= set(analyzed)


def test_workspace_keys(run_cli):
    out = run_json(run_cli, "workspace", "five-bar", "--grid", "7")
    assert {"samples", "reachable", "loops", "actuators", "bounds"} <= set(out)
    assert out["samples"] == 49 and set(out["loops"]) == {"L1"}
    assert all(len(box) == 4 for box in out["bounds"].values() if box is not None)


@pytest.mark.slow
def test_simulate_keys(run_cli):
    out = run_json(run_cli, "simulate", "four-bar")
    assert {"poses", "max_deviation", "scale", "relative", "tolerance", "per_pose"} <= set(out)
    assert out["poses"] >= 8 and len(out["per_pose"]) == out["poses"]
    assert out["relative"] == pytest.approx(out["max_deviation"] / out["scale"])
    for pose in out["per_pose"]:
        assert {"inputs", "max_deviation", "worst"} <= set(pose)


def test_drive_keys(run_cli):
    out = run_json(run_cli, "drive", "lizard", "--backend", "fake", "--set", "R1=120")
    assert {"backend", "frames_sent", "commands"} <= set(out)
    assert out["backend"] == "fake" and out["frames_sent"] == len(out["commands"]) == 1
    (command,) = out["commands"]
    assert set(command) == {"t", "pulses"} and set(command["pulses"]) == {"0", "1", "2", "3"}
