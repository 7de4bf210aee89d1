"""Full-turn actuators and gaits that turn a crank (spec section 5)."""

import json
import subprocess
import sys

import numpy as np
import pytest

from topo.analysis import assembly_plan
from topo.errors import MechanismFileError
from topo.kinematics.gaits import check_assembles, interpolate, key_values, rates, sample
from topo.loader import load, load_text
from topo.physics.check import spread_poses

FOUR_BAR = """\
name: crank-rocker
links: {ground: {}, crank: {}, coupler: {}, rocker: {}}
joints:
  A: {links: [ground, crank], at: [0, 0]}
  B: {links: [crank, coupler], at: [0, 1]}
  C: {links: [coupler, rocker], at: [3, 3.5]}
  D: {links: [rocker, ground], at: [4, 0]}
"""


def crank(actuator: str, gaits: str = "") -> str:
    return FOUR_BAR + f"actuators:\n  A: {actuator}\n" + gaits


def topo_cli(*args):
    return subprocess.run([sys.executable, "-m", "topo", *args], capture_output=True, text=True, timeout=120)


def test_continuous_crank_takes_any_value_modulo_360():
    m = load_text(crank("{continuous: true}"))
    plan = assembly_plan(m)
    plan.check({"A": np.array([225.0, -900.0, 3600.0])})  # never refused
    sol = plan.solve({"A": np.array([225.0, -135.0, 585.0])})
    assert sol.reachable.all()
    for name in ("B", "C"):
        assert np.allclose(sol.joints[name][0], sol.joints[name][1], atol=1e-12)
        assert np.allclose(sol.joints[name][0], sol.joints[name][2], atol=1e-12)


@pytest.mark.slow
def test_a_range_of_a_whole_turn_accepts_225(tmp_path):
    # issue 12: [-180, 180] refused 225 although it is the pose at -135
    path = tmp_path / "m.yaml"
    path.write_text(crank("{range: [-180, 180]}", "gaits:\n  g: {period: 1, frames: [{A: 225}, {A: 300}]}\n"))
    out = topo_cli("solve", str(path), "--set", "A=225", "--json")
    assert out.returncode == 0, out.stderr
    pose = json.loads(out.stdout)
    assert pose["inputs"]["A"] == pytest.approx(-135.0)  # reported in [-180, 180)
    ref = json.loads(topo_cli("solve", str(path), "--set", "A=-135", "--json").stdout)
    assert np.allclose(pose["joints"]["C"], ref["joints"]["C"], atol=1e-12)


def test_simulate_never_picks_the_same_pose_twice_on_a_full_turn():
    # issue 12: -179.3 and 178.6 degrees were both chosen: one pose, twice
    for text in (crank("{range: [-180, 180]}"), crank("{continuous: true}")):
        m = load_text(text)
        plan = assembly_plan(m)
        values = [p["A"] for p in spread_poses(m, plan, 8, 5.0)[:8]]
        assert all(-180.0 <= v < 180.0 for v in values)
        gaps = [abs((a - b + 180.0) % 360.0 - 180.0) for i, a in enumerate(values) for b in values[:i]]
        assert min(gaps) > 30.0, values  # 8 poses on a circle: 45 degrees apart at best


def test_turns_unwrap_the_frames_monotonically_over_many_cycles():
    m = load("jansen-leg")
    gait = m.gait("walk")
    assert gait.turns == {"O": -1}
    keys = key_values(gait, "O")
    assert keys.tolist() == [0.0, -90.0, -180.0, -270.0, -360.0]
    t, values = sample(gait, ["O"], rate=50, cycles=3)
    steps = np.diff(values["O"])
    assert np.all(steps < 0)  # never backwards
    assert values["O"][-1] - values["O"][0] == pytest.approx(-3 * 360.0)
    # the speed is the slope of the interpolation (continuous-rotation servos are driven by it)
    assert np.allclose(rates(gait, ["O"], t[:-1])["O"], steps / np.diff(t))


def test_klann_crank_turns_the_other_way():
    gait = load("klann-leg").gait("walk")
    values = interpolate(gait, ["shaft"], np.linspace(0.0, 2.0, 81))["shaft"]
    assert np.all(np.diff(values) > 0) and values[-1] - values[0] == pytest.approx(360.0)


def test_several_turns_per_cycle():
    text = crank("{continuous: true}", "gaits:\n  g: {period: 1, frames: [{A: 0}, {A: 240}, {A: 120}], "
                                       "turns: {A: 2}}\n")
    gait = load_text(text).gait("g")
    assert key_values(gait, "A").tolist() == [0.0, 240.0, 480.0, 720.0]


def test_without_turns_a_full_turn_takes_the_shorter_way():
    text = crank("{range: [-180, 180]}", "gaits:\n  g: {period: 1, frames: [{A: 170}, {A: -170}]}\n")
    gait = load_text(text).gait("g")
    values = interpolate(gait, ["A"], [0.0, 0.25, 0.5])["A"]
    assert values.tolist() == pytest.approx([170.0, 180.0, 190.0])  # through 180, not through 0


def test_every_pose_of_a_turning_gait_assembles_and_covers_the_whole_turn():
    m = load("jansen-leg")
    plan = assembly_plan(m)
    count = check_assembles(plan, m.gait("walk"), rate=50.0)
    assert count == 100
    t = np.linspace(0.0, 2.0, 201)
    sol = plan.solve(interpolate(m.gait("walk"), ["O"], t), path=True)
    foot = np.asarray(sol.points["foot"])
    assert sol.reachable.all()
    assert np.ptp(foot[:, 0]) > 60.0  # the whole foot path, not a swing back and forth
    assert np.allclose(foot[0], foot[-1], atol=1e-9)


@pytest.mark.slow
@pytest.mark.parametrize("actuator, gaits, line, words", [
    ("{range: [0, 300]}", "gaits:\n  g: {period: 1, frames: [{A: 0}, {A: 90}], turns: {A: 1}}\n",
     11, "which is not continuous"),
    ("{continuous: true}", "gaits:\n  g: {period: 1, frames: [{A: 0}, {A: 90}], turns: {A: 0}}\n",
     11, "non-zero whole number"),
    ("{continuous: true}", "gaits:\n  g: {period: 1, frames: [{A: 0}, {A: 90}], turns: {A: 1.5}}\n",
     11, "whole number"),
    ("{continuous: true}", "gaits:\n  g: {period: 1, frames: [{A: 0}, {A: 90}], turns: {B: 1}}\n",
     11, "which is not an actuator"),
    ("{continuous: true}", "gaits:\n  g: {period: 1, frames: [{A: 0}, {A: 120}, {A: 240}], turns: {A: 2}}\n",
     11, "advance 360"),
    ("{range: [0, 300]}", "gaits:\n  g:\n    period: 1\n    frames:\n      - {A: 10}\n      - {A: 250}\n",
     14, "steps by 240 degrees from frame 1 to frame 2, more than 180"),
    ("{continuous: true}", "gaits:\n  g:\n    period: 1\n    frames:\n      - {A: 0}\n      - {A: 180}\n",
     14, "no shorter way"),
    ("{continuous: true, range: [0, 90]}", "", 9, "drop the range"),
    ("{continuous: yes please}", "", 9, "must be true or false"),
])
def test_bad_turns_are_located_file_errors(tmp_path, actuator, gaits, line, words):
    path = tmp_path / "bad.yaml"
    path.write_text(crank(actuator, gaits))
    with pytest.raises(MechanismFileError) as info:
        load(path)
    assert any(p.line == line and words in p.message for p in info.value.problems), str(info.value)
    out = topo_cli("analyze", str(path))
    assert out.returncode == 2 and out.stdout == "" and f"bad.yaml:{line}:" in out.stderr


def test_continuous_is_for_revolute_pairs_only():
    text = """\
name: slider
links: {ground: {}, crank: {}, rod: {}, slider: {}}
joints:
  A: {links: [ground, crank], at: [0, 0]}
  B: {links: [crank, rod], at: [1, 0]}
  C: {links: [rod, slider], at: [4, 0]}
  D: {type: P, links: [ground, slider], at: [4, 0], axis: [1, 0]}
actuators:
  D: {continuous: true}
"""
    with pytest.raises(MechanismFileError, match=r"<string>:9:19: continuous is only for R actuators"):
        load_text(text)


@pytest.mark.slow
def test_simulate_gait_turns_the_crank_in_pymunk():
    out = topo_cli("simulate", "klann-leg", "--gait", "walk", "--poses", "2", "--json")
    assert out.returncode == 0, out.stderr
    report = json.loads(out.stdout)
    assert report["passed"]
    assert report["gait"]["max_tracking"] < 0.02 * report["scale"]
