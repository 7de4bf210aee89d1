"""Mechanisms whose loops reach the built part only through a pin of three or more links.

Yang's SOC decomposition took a loop when one of its *links* was built; a loop
through a pin of (ground, u, w) crosses the ground there without listing it,
so a quadruped of Minitaur five-bar legs on coaxial hip pins (two or more such
legs) and a pair of bars on one ground pin crashed ``analyze``.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import yaml
from corpus import independent_mobility

from topo.analysis import solve_pose
from topo.loader import load

DATA = Path(__file__).parent / "data"


def _analyze(run_cli, name):
    status, out, err = run_cli("analyze", DATA / f"{name}.yaml", "--json")
    assert status == 0, err
    return json.loads(out)


def test_minitaur_quadruped_on_coaxial_hip_pins(run_cli):
    report = _analyze(run_cli, "minitaur-quadruped")
    assert report["counts"] == {"links": 17, "joints": 20, "loops": 4}
    assert [loop["kind"] for loop in report["loops"]] == ["four-bar"] * 4  # upper_l H upper_r: the pin, not the body
    assert report["dof"] == {"grubler": 8, "poc": 8, "numeric": 8}
    assert report["driving"]["valid"] and report["driving"]["f_star"] == 0
    assert [sum(1 for b in report["poc"]["branches"] if b.get("loop") == loop["id"]) for loop in report["loops"]] \
        == [1, 1, 1, 1]
    dof, decided, _ = independent_mobility(yaml.safe_load((DATA / "minitaur-quadruped.yaml").read_text()))
    assert (dof, decided) == (8, True)


def test_minitaur_legs_solve_and_keep_their_lengths():
    m = load(DATA / "minitaur-quadruped.yaml")
    sol = solve_pose(m, {"H0": -30.0, "H1#2": -100.0, "H3": -80.0})
    for leg in range(4):
        hip, kl, kr, foot = (np.asarray(sol.joints[f"{p}{leg}"][0]) for p in ("H", "KL", "KR", "F"))
        assert abs(np.hypot(*(kl - hip)) - 10) < 1e-9 and abs(np.hypot(*(kr - hip)) - 10) < 1e-9
        assert abs(np.hypot(*(foot - kl)) - 20) < 1e-9 and abs(np.hypot(*(foot - kr)) - 20) < 1e-9
    angle = np.degrees(np.arctan2(*(np.asarray(sol.joints["KL0"][0]) - sol.joints["H0"][0])[::-1]))
    assert abs(angle - -30.0) < 1e-9


def test_two_bars_on_one_ground_pin_turn_together(run_cli):
    report = _analyze(run_cli, "four-bar-and-coaxial-pair")
    assert report["dof"] == {"grubler": 1, "poc": 2, "numeric": 2}
    assert report["inactive"] == ["F"]  # u and w turn together: F never moves
    (l1, l2) = report["loops"]
    assert l2["joints"] == ["E", "F"] and l2["xi"] == 2
    assert any("Grübler-Kutzbach gives F = 1" in w for w in report["warnings"])


def test_redundant_coaxial_bearing_is_one_dof_with_a_redundant_pair(run_cli):
    report = _analyze(run_cli, "redundant-bearing")
    assert report["dof"] == {"grubler": -1, "poc": 1, "numeric": 1}
    assert report["loops"][0]["joints"] == ["A", "A2"] and report["loops"][0]["xi"] == 1  # coaxial
    assert report["driving"]["valid"] and report["solution"]["solved"]
    status, out, err = run_cli("solve", DATA / "redundant-bearing.yaml", "--set", "A=100", "--json")
    assert status == 0, err
    pose = json.loads(out)
    assert pose["joints"]["A"] == pose["joints"]["A2"] == [0.0, 0.0]
    b = np.array(pose["joints"]["B"])
    assert abs(np.hypot(*b) - np.hypot(1, 2)) < 1e-9


def test_crank_pinned_twice_is_locked(run_cli):
    report = _analyze(run_cli, "locked-crank")
    assert report["dof"]["numeric"] == 0 and report["dof"]["poc"] == 0
    assert not report["driving"]["valid"] and "inactive pair A" in report["driving"]["reason"]
    status, out, err = run_cli("solve", DATA / "locked-crank.yaml", "--set", "A=30")
    assert status == 3 and "loop L1 (two-bar: A A2) cannot be assembled" in err
    status, out, err = run_cli("workspace", DATA / "locked-crank.yaml", "--grid", "5", "--json")
    assert status == 0, err
    sweep = json.loads(out)
    assert (sweep["samples"], sweep["reachable"], sweep["loops"]) == (5, 0, {"L1": 0})  # it never turns


def test_plate_held_by_a_pin_and_a_slide_moves_with_its_coupler(run_cli):
    report = _analyze(run_cli, "plate-on-coupler")
    assert report["dof"] == {"grubler": 0, "poc": 1, "numeric": 1}
    assert "S" in report["inactive"]
    for value in ("10", "60", "110"):
        status, out, err = run_cli("solve", DATA / "plate-on-coupler.yaml", "--set", f"A={value}", "--json")
        assert status == 0, err
        pose = json.loads(out)
        e, s, b = (np.array(pose["joints"][n]) for n in ("E", "S", "B"))
        assert abs(np.hypot(*(s - e)) - np.hypot(1, 0.5)) < 1e-9  # the plate keeps its shape on the coupler
        assert abs(np.hypot(*(e - b)) - np.hypot(1, 1)) < 1e-9


def test_a_declared_crank_left_free_is_a_finding_not_a_crash(tmp_path, run_cli):
    path = tmp_path / "free-crank.yaml"
    path.write_text((DATA / "redundant-bearing.yaml").read_text().replace(
        "  D: {links: [rocker, ground], at: [4, 0]}\n",
        "  D: {links: [rocker, ground], at: [4, 0]}\n  F: {links: [ground, flag], at: [6, 0]}\n").replace(
        "rocker: {}}", "rocker: {}, flag: {}}"))
    status, out, err = run_cli("analyze", path, "--json")
    assert status == 0, err
    report = json.loads(out)
    assert report["dof"]["numeric"] == 2 and not report["driving"]["valid"]
    assert any("leave links flag free to move" in w for w in report["warnings"])
    status, out, err = run_cli("solve", path, "--set", "A=30")
    assert status == 2 and "leave links flag free to move" in err
