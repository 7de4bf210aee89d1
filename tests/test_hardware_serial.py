"""The arduino backend on a real pyserial port: a pseudo-terminal with the topo-sketch emulator."""

from __future__ import annotations

import os
import threading
import time

import pytest

import hardware
from hardware.arduino import RESENDS, ArduinoBackend
from hardware.clock import ManualClock
from hardware.emulators.topo_servo import TopoServoEmulator
from hardware.player import plan_gait, play
from hardware.protocol import encode, parse
from topo import load
from topo.errors import HardwareError
from topo.model import ServoCalibration

pytestmark = pytest.mark.skipif(not hasattr(os, "openpty"), reason="needs pseudo-terminals")

LIZARD = load("lizard")
FAST = {"timeout": 0.1, "connect_timeout": 0.6}


@pytest.fixture
def board():
    """Start topo-servo emulators; every one is closed at the end."""
    started = []

    def make(**options) -> TopoServoEmulator:
        emulator = TopoServoEmulator(**options).start()
        started.append(emulator)
        return emulator

    yield make
    for emulator in started:
        emulator.close()


def words(emulator):
    return [word for _, word, _ in emulator.frames]


def test_handshake_after_the_boot_banner(board):
    emu = board(boot_s=0.15)
    with hardware.open_backend(f"arduino://{emu.port}", **FAST) as host:
        assert host.state["device"] == f"topo-servo 1 (12 channels) on {emu.port}"
        assert host.channels == 12
    assert emu.opens == 1                     # the open reset the board once
    assert words(emu) == ["HELLO", "STOP"]    # HELLOs sent while it booted were never seen


def test_full_gait_exact_pulses_and_frame_order(board):
    emu = board()
    walk = plan_gait(LIZARD, "walk")
    with hardware.open_backend("arduino", emu.port, **FAST) as host:
        assert play(walk, host, ManualClock()).sent == 101
    expected = [walk.command(i) for i in range(len(walk))]
    assert emu.moves == expected
    assert words(emu) == ["HELLO"] + ["ATTACH"] * 4 + ["WATCHDOG"] + ["MOVE"] * 101 + ["STOP"]
    assert [args for _, word, args in emu.frames if word == "ATTACH"] == [
        ("0", "3", "544", "2400"), ("1", "5", "544", "2400"), ("2", "6", "544", "2400"), ("3", "9", "544", "2400")]
    assert emu.frames[5][2] == ("500",)
    seqs = [seq for seq, _, _ in emu.frames]
    assert seqs == list(range(1, len(seqs) + 1))
    assert emu.attached == {} and emu.replays == 0


def test_checksum_error_is_answered_by_a_resend(board):
    emu = board(corrupt_requests=(3,))         # the second ATTACH arrives garbled
    with hardware.open_backend("arduino", emu.port, **FAST) as host:
        host.attach(LIZARD.hardware)
    attaches = [args for _, word, args in emu.frames if word == "ATTACH"]
    assert attaches == [("0", "3", "544", "2400"), ("1", "5", "544", "2400"),
                        ("2", "6", "544", "2400"), ("3", "9", "544", "2400")]
    assert bytes(emu.received).count(b",ATTACH,1,5,544,2400*") == 2   # sent twice, executed once


def test_garbled_reply_is_no_reply_and_the_board_does_not_execute_twice(board):
    emu = board(corrupt_replies=(2,))          # the answer to the first ATTACH is garbled
    with hardware.open_backend("arduino", emu.port, **FAST) as host:
        host.attach(LIZARD.hardware[:1])
        host.move({0: 1500})
    assert emu.replays == 1
    assert words(emu) == ["HELLO", "ATTACH", "WATCHDOG", "MOVE", "STOP"]
    assert emu.moves == [{0: 1500}]


def test_board_that_never_answers_fails_fast(board):
    emu = board(silent=True)
    host = hardware.open_backend("arduino", emu.port, do_not_open=True, timeout=0.05, connect_timeout=0.3)
    with pytest.raises(HardwareError, match="no topo-servo board answered within 0.3 s"):
        host.open()
    assert host.state["connected"] is False
    assert bytes(emu.received).count(b"HELLO") >= 1


def test_board_that_stops_mid_gait_gets_the_emergency_stop(board):
    emu = board(hang_after=20)
    walk = plan_gait(LIZARD, "walk")
    host = hardware.open_backend("arduino", emu.port, timeout=0.05, connect_timeout=0.6)
    with pytest.raises(HardwareError, match=f"no valid reply to MOVE after {1 + RESENDS} tries"), host:
        play(walk, host, ManualClock())
    time.sleep(0.05)
    assert len(emu.moves) == 20 - 6           # HELLO, 4 ATTACH, WATCHDOG, then 14 MOVEs
    tail = bytes(emu.received).rsplit(b"MOVE", 1)[1]
    assert b"!" in tail                        # the link was down: '!' rather than STOP
    assert "stopped answering" in host.state["last_error"]


def test_unplugged_mid_gait(board):
    emu = board()
    walk = plan_gait(LIZARD, "walk")

    class UnplugClock(ManualClock):
        def sleep(self, seconds):
            super().sleep(seconds)
            if self.now() > 0.5 and not emu._unplug.is_set():
                emu.unplug()
                time.sleep(0.05)

    clock = UnplugClock()
    with pytest.raises(HardwareError, match="unplugged|stopped answering"):
        with hardware.open_backend("arduino", emu.port, **FAST) as host:
            play(walk, host, clock)
    assert 0 < len(emu.moves) < len(walk)


def test_a_port_that_cannot_open():
    with pytest.raises(HardwareError, match="cannot open port /dev/nonexistent-topo"):
        hardware.open_backend("arduino:///dev/nonexistent-topo", **FAST)


def test_board_that_did_not_reset_cannot_replay_an_old_session(board):
    # An old host left seq 2 in the board's replay memory; our ATTACH is seq 2 too.
    emu = board(resets_on_open=False, old_session=True)
    assert emu.attached == {0: (3, 600, 2400)}
    with hardware.open_backend("arduino", emu.port, **FAST) as host:
        host.attach([ServoCalibration("R1", 0, 3)])
        assert emu.attached == {0: (3, 544, 2400)}
    assert emu.opens == 1 and emu.replays == 0
    assert emu.frames[:2] == [(1, "HELLO", ()), (2, "ATTACH", ("0", "3", "544", "2400"))]


def test_device_refusal_keeps_the_link_and_stops_cleanly(board):
    emu = board(pins=range(2, 10))             # a board without pin 11
    host = hardware.open_backend("arduino", emu.port, **FAST)
    with pytest.raises(HardwareError, match="refused ATTACH: PIN"), host:
        host.attach([ServoCalibration("R1", 0, 11)])
    assert words(emu)[-1] == "STOP"            # an orderly STOP, not the emergency byte
    assert b"!" not in bytes(emu.received)


def test_unsolicited_watchdog_ends_the_session(board):
    emu = board()
    with hardware.open_backend("arduino", emu.port, **FAST) as host:
        host.attach(LIZARD.hardware[:1])
        emu.send(encode(0, "WATCHDOG"))       # as if the board's watchdog fired
        with pytest.raises(HardwareError, match="watchdog detached the servos"):
            host.move({0: 1500})


def test_idle_host_keeps_the_watchdog_fed(board):
    emu = board()
    with hardware.open_backend("arduino", emu.port, watchdog_ms=120, **FAST) as host:
        host.attach(LIZARD.hardware[:1])
        host.move({0: 1500})
        time.sleep(0.5)                       # four watchdog periods without a command
        host.move({0: 1600})
    assert emu.watchdog_fired == 0
    assert words(emu).count("PING") >= 3
    assert emu.moves == [{0: 1500}, {0: 1600}]


def test_board_watchdog_detaches_when_the_host_goes_silent(board):
    import serial

    emu = board(resets_on_open=False)
    link = serial.serial_for_url(emu.port, baudrate=115200, timeout=1)
    for seq, command in enumerate([("HELLO",), ("ATTACH", 0, 3, 544, 2400), ("WATCHDOG", 100),
                                   ("MOVE", "0:1500")], start=1):
        link.write(encode(seq, *command))
        assert parse(link.readline()).word == "OK"
    assert emu.pulses == {0: 1500}
    assert link.readline() == encode(0, "WATCHDOG")
    link.close()
    assert emu.watchdog_fired == 1 and emu.attached == {}


def test_emergency_stop_byte(board):
    emu = board()
    with hardware.open_backend("arduino", emu.port, **FAST) as host:
        host.attach(LIZARD.hardware)
        host.move({0: 1500, 1: 1500, 2: 1500, 3: 1500})
        assert isinstance(host, ArduinoBackend)
        assert host.emergency_stop() is True  # confirmed by $0,ESTOP
        assert emu.estops == 1 and emu.attached == {} and host.state["attached"] == []
        host.attach(LIZARD.hardware[:1])      # and the session goes on
        host.move({0: 1500})
    assert emu.moves[-1] == {0: 1500}


def test_the_pinger_thread_ends_with_the_backend(board):
    emu = board()
    before = threading.active_count()
    with hardware.open_backend("arduino", emu.port, **FAST) as host:
        host.attach(LIZARD.hardware[:1])
        assert threading.active_count() == before + 1
    assert threading.active_count() == before


def test_close_and_open_again(board):
    emu = board()
    host = hardware.open_backend("arduino", emu.port, watchdog_ms=120, **FAST)
    for session in range(2):
        with host:
            host.attach(LIZARD.hardware[:1])
            host.move({0: 1500 + session})
            time.sleep(0.3)                   # the pinger of this session feeds the watchdog
            host.move({0: 1600 + session})
    assert emu.opens == 2 and emu.watchdog_fired == 0
    assert emu.moves[-2:] == [{0: 1501}, {0: 1601}]
