"""``topo drive`` and ``topo ports`` end to end: fake, arduino and firmata (emulated on ptys)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time

import pytest
from children import interrupt, interruptible

from hardware.clock import ManualClock
from hardware.emulators.firmata import FirmataEmulator
from hardware.emulators.topo_servo import TopoServoEmulator
from topo.commands import drive
from topo.loader import resolve

needs_pty = pytest.mark.skipif(not hasattr(os, "openpty"), reason="needs pseudo-terminals")
FAST = ("--timeout", "0.1", "--connect-timeout", "0.6")


@pytest.fixture
def manual_clock(monkeypatch):
    """Pace gaits on a manual clock: a two-second gait runs at once."""
    clock = ManualClock()
    monkeypatch.setattr(drive, "CLOCK", clock)
    return clock


@pytest.fixture
def emulators():
    started = []

    def make(kind, **options):
        emulator = kind(**options).start()
        started.append(emulator)
        return emulator

    yield make
    for emulator in started:
        emulator.close()


def variant(tmp_path, old: str, new: str):
    text = resolve("lizard").read_text()
    assert old in text
    path = tmp_path / "variant.yaml"
    path.write_text(text.replace(old, new, 1))
    return path


def test_fake_walk_json(run_cli, manual_clock):
    status, out, err = run_cli("drive", "lizard", "--backend", "fake", "--json")
    assert status == 0 and err == ""
    report = json.loads(out)
    assert report["backend"] == "fake" and report["frames_sent"] == 101
    assert len(report["commands"]) == 101
    assert report["commands"][0] == {"t": 0.0, "pulses": {"0": 1441, "1": 864, "2": 1276, "3": 781}}
    assert report["commands"][50]["t"] == 1.0
    assert report["commands"][-1]["pulses"] == report["commands"][0]["pulses"]
    assert manual_clock.now() == pytest.approx(2.0)


@needs_pty
def test_transcript_is_the_same_for_every_backend_and_is_what_the_boards_decoded(
        run_cli, manual_clock, emulators):
    topo_board = emulators(TopoServoEmulator)
    firmata_board = emulators(FirmataEmulator)
    reports = {}
    for backend, port in (("fake", None), ("arduino", topo_board.port), ("firmata", firmata_board.port)):
        args = ["drive", "lizard", "--backend", backend, "--json", "--cycles", "2", "--rate", "25"]
        if port:
            args += ["--port", port, *FAST]
        status, out, err = run_cli(*args)
        assert status == 0, err
        reports[backend] = json.loads(out)
    time.sleep(0.05)
    commands = reports["fake"]["commands"]
    # 4 s at 25 Hz is 101 poses, plus the key frames at 0.5, 1.5, 2.5 and 3.5 s off that grid.
    assert len(commands) == 105 and reports["fake"]["frames_sent"] == 105
    assert [c["t"] for c in commands if c["t"] % 0.04 > 1e-9 and 0.04 - c["t"] % 0.04 > 1e-9] == [0.5, 1.5, 2.5, 3.5]
    for backend in ("arduino", "firmata"):
        assert reports[backend]["commands"] == commands
        assert reports[backend]["frames_sent"] == 105
    decoded = [{str(ch): us for ch, us in move.items()} for move in topo_board.moves]
    assert decoded == [c["pulses"] for c in commands]
    pins = {"0": 3, "1": 5, "2": 6, "3": 9}
    assert firmata_board.writes == [(pins[ch], us) for c in commands for ch, us in c["pulses"].items()]


@needs_pty
def test_text_report(run_cli, manual_clock, emulators):
    board = emulators(TopoServoEmulator)
    status, out, err = run_cli("drive", "lizard", "--backend", f"arduino://{board.port}", *FAST)
    assert status == 0, err
    assert out.splitlines()[0] == f"lizard: gait 'walk' on topo-servo 1 (12 channels) on {board.port}"
    assert "101 pose commands over 2 s, then STOP" in out
    assert "channel 3 (pin 9) R12: 781..1276 us" in out


def test_one_pose_with_set(run_cli):
    status, out, err = run_cli("drive", "lizard", "--backend", "fake", "--set", "R1=120", "--json")
    assert status == 0, err
    report = json.loads(out)
    assert report["frames_sent"] == 1
    assert report["commands"] == [{"t": 0.0, "pulses": {"0": 1781, "1": 1266, "2": 1266, "3": 1266}}]


@needs_pty
def test_board_that_never_answers_exits_4(run_cli, emulators):
    board = emulators(TopoServoEmulator, silent=True)
    status, out, err = run_cli("drive", "lizard", "--backend", "arduino", "--port", board.port,
                               "--timeout", "0.05", "--connect-timeout", "0.2")
    assert (status, out) == (4, "")
    assert err == (f"topo: error: {board.port}: no topo-servo board answered within 0.2 s (is the topo_servo "
                   "sketch flashed, at 115200 baud? StandardFirmata needs the firmata backend)\n")


@needs_pty
@pytest.mark.parametrize("kind, backend", [(TopoServoEmulator, "arduino"), (FirmataEmulator, "firmata")])
def test_board_that_stops_mid_gait_exits_4(run_cli, emulators, kind, backend, tmp_path):
    board = emulators(kind, hang_after=30)
    # A short real-time gait: Firmata's liveness check runs on real time.
    path = variant(tmp_path, "period: 2.0", "period: 0.8")
    status, out, err = run_cli("drive", path, "--backend", backend, "--port", board.port,
                               "--timeout", "0.05", "--connect-timeout", "0.6")
    assert (status, out) == (4, "")
    assert "stopped answering" in err
    time.sleep(0.05)
    received = bytes(board.received)
    if backend == "arduino":
        assert received.endswith(b"!")
    else:
        assert received.endswith(b"\xf4\x03\x01\xf4\x05\x01\xf4\x06\x01\xf4\x09\x01")


def test_port_that_cannot_open_exits_4(run_cli):
    status, out, err = run_cli("drive", "lizard", "--backend", "arduino:///dev/nonexistent-topo")
    assert (status, out) == (4, "")
    assert err.startswith("topo: error: cannot open port /dev/nonexistent-topo:")


@needs_pty
def test_unreachable_gait_sends_nothing(run_cli, emulators, tmp_path):
    board = emulators(TopoServoEmulator)
    path = variant(tmp_path, "- {R1: 130, R5: 74, R11: 59, R12: 145}", "- {R1: 160, R5: 0, R11: 59, R12: 145}")
    status, out, err = run_cli("drive", path, "--backend", "arduino", "--port", board.port, *FAST)
    assert (status, out) == (3, "")
    assert f"{path}:" in err and "loop L1" in err and "nothing was sent" in err
    time.sleep(0.05)
    assert board.opens == 0 and bytes(board.received) == b""


@needs_pty
def test_firmata_refuses_limits_it_cannot_send_before_opening(run_cli, emulators, tmp_path):
    board = emulators(FirmataEmulator)
    path = variant(tmp_path, "R1:  {channel: 0, pin: 3}", "R1:  {channel: 0, pin: 3, min_us: 500}")
    status, out, err = run_cli("drive", path, "--backend", "firmata", "--port", board.port, *FAST)
    assert (status, out) == (2, "")
    (line,) = err.splitlines()
    assert line.startswith(f"topo: error: {path}:")
    assert "min_us 500 is below 544" in line and "(backend firmata)" in line
    assert board.opens == 0


@needs_pty
def test_ctrl_c_stops_the_servos(run_cli, emulators, monkeypatch):
    board = emulators(TopoServoEmulator)

    class Interrupted(ManualClock):
        def sleep(self, seconds):
            super().sleep(seconds)
            if self.now() > 0.3:
                raise KeyboardInterrupt

    monkeypatch.setattr(drive, "CLOCK", Interrupted())
    status, out, err = run_cli("drive", "lizard", "--backend", "arduino", "--port", board.port, *FAST)
    assert (status, out, err) == (130, "", "topo: error: interrupted\n")
    assert board.frames[-1][1] == "STOP" and board.attached == {}
    assert 0 < len(board.moves) < 101


@pytest.mark.parametrize("args, message", [
    (("--set", "R1=120", "--gait", "walk"), "does not go with --gait"),
    (("--set", "R1=120", "--set", "R1=121"), "R1 is given twice"),
    (("--set", "R1=200"), "outside its range"),
    (("--gait", "run"), "no gait 'run'"),
    (("--rate", "0"), "rate"),
    (("--port", "/dev/x"), "takes no port"),
    (("--timeout", "0.1"), "takes no option timeout"),
])
def test_usage_errors_exit_2(run_cli, manual_clock, args, message):
    status, out, err = run_cli("drive", "lizard", "--backend", "fake", *args)
    assert (status, out) == (2, "")
    assert message in err


def test_mechanism_without_hardware_exits_2(run_cli):
    status, out, err = run_cli("drive", "five-bar", "--backend", "fake", "--set", "A=100")
    assert (status, out) == (2, "")
    assert "no hardware section" in err


def test_unknown_backend_exits_2(run_cli):
    status, out, err = run_cli("drive", "lizard", "--backend", "serial")
    assert (status, out) == (2, "")
    assert "unknown backend 'serial'" in err


@pytest.mark.slow
def test_real_time_run_of_the_console_script(tmp_path):
    # One short gait paced by the system clock, through the installed command.
    path = variant(tmp_path, "period: 2.0", "period: 0.8")
    done = subprocess.run(["topo", "drive", str(path), "--backend", "fake", "--json"],
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    report = json.loads(done.stdout)
    assert report["frames_sent"] == 41
    assert [c["t"] for c in report["commands"]] == pytest.approx([i * 0.02 for i in range(41)])


def test_ports_lists_serial_ports(run_cli, monkeypatch):
    from serial.tools import list_ports
    from serial.tools.list_ports_common import ListPortInfo

    status, out, err = run_cli("ports", "--json")
    assert status == 0 and isinstance(json.loads(out), list)

    uno = ListPortInfo("/dev/ttyACM7")
    uno.vid, uno.pid, uno.description = 0x2341, 0x0043, "Arduino Uno"
    other = ListPortInfo("/dev/ttyS9")
    monkeypatch.setattr(list_ports, "comports", lambda: [uno, other])
    status, out, err = run_cli("ports")
    assert status == 0
    assert out.splitlines() == ["/dev/ttyACM7  Arduino Uno  [Arduino]", "/dev/ttyS9    n/a"]
    status, out, err = run_cli("ports", "--json")
    rows = json.loads(out)
    assert [r["device"] for r in rows] == ["/dev/ttyACM7", "/dev/ttyS9"]
    assert rows[0]["vid"] == 0x2341 and rows[0]["board"] == "Arduino" and rows[1]["board"] is None

    monkeypatch.setattr(list_ports, "comports", lambda: [])
    status, out, err = run_cli("ports")
    assert status == 0 and out.startswith("no serial ports found")


@pytest.mark.slow
@needs_pty
def test_emulator_command_serves_a_port_for_topo_drive():
    served = subprocess.Popen([sys.executable, "-m", "hardware.emulators", "topo-servo"],
                              stdout=subprocess.PIPE, text=True, preexec_fn=interruptible)
    try:
        banner = served.stdout.readline().split()
        assert banner[:3] == ["topo-servo", "emulator", "on"]
        done = subprocess.run(["topo", "drive", "lizard", "--backend", f"arduino://{banner[3]}", "--set",
                               "R1=125", "--json"], capture_output=True, text=True, timeout=60)
        assert done.returncode == 0, done.stderr
        assert served.stdout.readline().strip() == "{0: 1833, 1: 1266, 2: 1266, 3: 1266}"
    finally:
        interrupt(served, timeout=10)
        assert served.returncode == 0
