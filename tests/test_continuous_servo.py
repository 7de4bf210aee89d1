"""A continuous actuator on a continuous-rotation servo: the pulse sets its speed (the same send path)."""

import json

import numpy as np
import pytest
from conftest import run_in_process

from hardware.commands import Motion, servo_commands
from topo.errors import MechanismFileError
from topo.loader import load, load_text
from topo.model import ServoCalibration

CRANK = """\
name: crank-rocker
links: {ground: {}, crank: {}, coupler: {}, rocker: {}}
joints:
  A: {links: [ground, crank], at: [0, 0]}
  B: {links: [crank, coupler], at: [0, 1]}
  C: {links: [coupler, rocker], at: [3, 3.5]}
  D: {links: [rocker, ground], at: [4, 0]}
actuators:
  A: ACTUATOR
hardware:
  A: SERVO
gaits:
  turn: {period: PERIOD, frames: [{A: 90}, {A: 180}, {A: -90}, {A: 0}], turns: {A: 1}}
"""


def crank(actuator="{continuous: true}", servo="{channel: 0, pin: 9, kind: continuous}", period="2"):
    return CRANK.replace("ACTUATOR", actuator).replace("SERVO", servo).replace("PERIOD", period)


topo_cli = run_in_process  # main() in-process; tests/test_cli.py runs the real console script


def test_speed_to_pulse_is_linear_from_stop_to_the_limits():
    servo = ServoCalibration("A", 0, 9, min_us=1000, max_us=2000, kind="continuous", stop_us=1520,
                             max_speed_deg_per_s=240, direction=-1)
    speeds = np.array([-240.0, -120.0, 0.0, 60.0, 240.0])
    expected = [1520 + 480 * 1.0, 1520 + 480 * 0.5, 1520, 1520 - 520 * 0.25, 1000]  # direction -1 flips
    assert servo.speed_pulses(speeds).tolist() == [int(np.floor(e + 0.5)) for e in expected]
    assert [servo.speed_pulse_us(s) for s in speeds] == servo.speed_pulses(speeds).tolist()
    assert servo.accepts(1e6)  # any angle: it has none


def test_the_command_path_sends_speeds_and_holds_a_pose_still():
    m = load_text(crank(servo="{channel: 1, pin: 9, kind: continuous, stop_us: 1500, max_speed_deg_per_s: 300}"))
    servo = m.hardware_for("A")
    values = {"A": np.array([123.0, 4567.0])}
    assert servo_commands(m, (servo,), Motion(values))[1].tolist() == [1500, 1500]  # a pose: stopped
    moving = servo_commands(m, (servo,), Motion(values, speeds={"A": np.array([150.0, -300.0])}))
    assert moving[1].tolist() == [1950, 544]
    with pytest.raises(Exception, match="faster than its continuous-rotation servo"):
        servo_commands(m, (servo,), Motion(values, speeds={"A": np.array([0.0, 301.0])}))


@pytest.mark.slow
def test_drive_turns_the_crank_at_the_gait_speed(tmp_path):
    path = tmp_path / "crank.yaml"
    path.write_text(crank(servo="{channel: 2, pin: 9, kind: continuous, stop_us: 1500, max_speed_deg_per_s: 360}"))
    out = topo_cli("drive", str(path), "--backend", "fake", "--json")
    assert out.returncode == 0, out.stderr
    report = json.loads(out.stdout)
    sent = [c["pulses"]["2"] for c in report["commands"]]
    # one turn counter-clockwise in 2 s: 180 deg/s, half the top speed, then stop
    assert sent[:-1] == [int(np.floor(1500 + (2400 - 1500) * 0.5 + 0.5))] * (len(sent) - 1)
    assert sent[-1] == 1500 and report["frames_sent"] == len(sent) == 101


@pytest.mark.slow
def test_the_bundled_jansen_leg_drives_its_crank_clockwise():
    out = topo_cli("drive", "jansen-leg", "--backend", "fake", "--json")
    assert out.returncode == 0, out.stderr
    sent = {c["pulses"]["0"] for c in json.loads(out.stdout)["commands"]}
    assert sent == {1500 - (1500 - 544) // 2, 1500}  # turns: -1 is below the stop pulse


def test_too_fast_for_the_servo_is_a_located_file_error(tmp_path):
    path = tmp_path / "crank.yaml"
    path.write_text(crank(servo="{channel: 0, pin: 9, kind: continuous, max_speed_deg_per_s: 300}", period="1"))
    out = topo_cli("drive", str(path), "--backend", "fake")
    assert out.returncode == 2 and out.stdout == ""
    assert f"{path}:13:" in out.stderr and "faster than its continuous-rotation servo" in out.stderr


def test_a_pose_cannot_be_sent_to_a_continuous_rotation_servo(tmp_path):
    path = tmp_path / "crank.yaml"
    path.write_text(crank())
    out = topo_cli("drive", str(path), "--backend", "fake", "--set", "A=30")
    assert out.returncode == 2 and "no position to be sent to" in out.stderr


@pytest.mark.parametrize("actuator, servo, words", [
    ("{continuous: true}", "{channel: 0, pin: 9}", "a positional servo cannot turn the continuous actuator"),
    ("{continuous: true}", "{channel: 0, pin: 9, kind: positional}", "a positional servo cannot turn"),
    ("{range: [0, 360]}", "{channel: 0, pin: 9, kind: continuous}", "holds no angle"),
    ("{continuous: true}", "{channel: 0, pin: 9, kind: wheel}", "must be 'positional'"),
    ("{continuous: true}", "{channel: 0, pin: 9, kind: continuous, stop_us: 3000}", "must lie between"),
    ("{continuous: true}", "{channel: 0, pin: 9, kind: continuous, max_speed_deg_per_s: 0}",
     "must be positive"),
])
def test_servo_kinds_are_checked_against_the_actuator(actuator, servo, words):
    text = crank(actuator, servo)
    if "range" in actuator:
        text = text.replace(", turns: {A: 1}", "")
    with pytest.raises(MechanismFileError) as info:
        load_text(text, "m.yaml")
    assert any(p.line == 11 and words in p.message for p in info.value.problems), str(info.value)


def test_stop_us_is_for_continuous_servos():
    text = crank("{range: [-180, 180]}", "{channel: 0, pin: 9, stop_us: 1500}").replace(", turns: {A: 1}", "")
    with pytest.raises(MechanismFileError, match="stop_us of 'A' is for kind: continuous"):
        load_text(text)


def test_jansen_hardware_is_a_continuous_servo():
    servo = load("jansen-leg").hardware_for("O")
    assert servo.continuous and servo.stop == 1500 and servo.max_speed_deg_per_s == 360.0
