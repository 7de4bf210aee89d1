"""SIGTERM and SIGHUP stop the servos like Ctrl-C: ``topo drive`` and ``topo gui``, every backend.

Each test runs the real command in a child process against a real device
end: the Python emulators of the topo sketch and of StandardFirmata on
pseudo-terminals (in this process, so the test reads what the device
received), or the fake backend. The signal is a real one, sent once the
child is driving. The children get default signal dispositions back (the
suite may run in the background with SIGINT ignored) and are killed if a
test fails (:mod:`children`).
"""

from __future__ import annotations

import json
import os
import re
import signal
import time
import urllib.request

import pytest
from children import child, topo_command

from hardware.emulators.firmata import FirmataEmulator
from hardware.emulators.topo_servo import TopoServoEmulator

pytestmark = pytest.mark.skipif(not hasattr(os, "openpty"), reason="needs pseudo-terminals")

SIGNALS = [pytest.param(signal.SIGTERM, id="SIGTERM"), pytest.param(signal.SIGHUP, id="SIGHUP")]
BACKENDS = ["fake", "arduino", "firmata"]


def wait_for(condition, what: str, timeout: float = 60.0):
    deadline = time.monotonic() + timeout
    while True:
        value = condition()
        if value:
            return value
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out waiting for {what}")
        time.sleep(0.02)


@pytest.fixture
def device(request):
    """(backend name, port arguments, emulator or None) for the backend of the test."""
    kind = request.param
    if kind == "fake":
        yield kind, [], None
        return
    emulator = (TopoServoEmulator if kind == "arduino" else FirmataEmulator)().start()
    try:
        yield kind, ["--port", emulator.port], emulator
    finally:
        emulator.close()


def pulsed(kind: str, emulator) -> int:
    """Poses the emulated board received so far."""
    return len(emulator.moves) if kind == "arduino" else len(emulator.writes)


def assert_stopped(kind: str, emulator) -> None:
    """The device's last word was STOP: no servo is attached."""
    if kind == "arduino":
        # STOP, or, when the signal came with a frame in flight (the link state unknown), the
        # emergency-stop byte '!', which the sketch obeys at once.
        assert emulator.attached == {}
        assert emulator.frames[-1][1] == "STOP" or emulator.estops >= 1
    elif kind == "firmata":
        assert emulator.attached == set() and emulator.writes


@pytest.mark.slow
@pytest.mark.parametrize("device", BACKENDS, indirect=True)
@pytest.mark.parametrize("signum", SIGNALS)
def test_a_signal_stops_topo_drive(device, signum):
    kind, port, emulator = device
    command = topo_command("drive", "lizard", "--backend", kind, *port, "--cycles", "100")
    with child(command) as process:
        # Driving: the board has poses, or (fake) the long drive announced itself on stderr.
        if emulator is not None:
            wait_for(lambda: pulsed(kind, emulator) >= 5, "poses on the board")
        else:
            first = process.stderr.readline()
            assert first.startswith("drive walk: 0 of 10001 poses"), first
        process.send_signal(signum)
        out, err = process.communicate(timeout=30)
    name = signal.Signals(signum).name
    assert process.returncode == 128 + signum, err
    assert out == "" and f"topo: error: stopped by {name}; STOP sent" in err
    if emulator is not None:
        assert_stopped(kind, emulator)
        assert pulsed(kind, emulator) < 10001 * 4


@pytest.mark.slow
@pytest.mark.parametrize("device", BACKENDS, indirect=True)
@pytest.mark.parametrize("signum", SIGNALS)
def test_a_signal_stops_topo_gui(device, signum):
    kind, port, emulator = device
    with child(topo_command("gui", "lizard", "--backend", kind, *port, "--no-browser")) as process:
        url = None
        while url is None:
            line = process.stdout.readline()
            assert line, process.stderr.read()
            match = re.search(r"http://127\.0\.0\.1:\d+/\?token=[\w-]+", line)
            url = match and match.group(0)
        request = urllib.request.Request(url.replace("/?", "/api/pose?"), method="POST",
                                         data=json.dumps({"inputs": {"R1": 120}}).encode(),
                                         headers={"Content-Type": "application/json"})
        state = json.load(urllib.request.urlopen(request, timeout=30))
        assert state["sent"] is not None and state["fault"] is None
        if emulator is not None:
            wait_for(lambda: pulsed(kind, emulator) >= 1, "the pose on the board")
        process.send_signal(signum)
        out, err = process.communicate(timeout=30)
    assert process.returncode == 0, err
    assert f"topo gui: stopped by {signal.Signals(signum).name}, STOP sent" in out
    if emulator is not None:
        assert_stopped(kind, emulator)
