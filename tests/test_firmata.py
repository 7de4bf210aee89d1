"""Firmata: the messages (hardware.firmata_protocol) and the backend against a StandardFirmata emulator."""

from __future__ import annotations

import os
import time

import pytest
import serial

import hardware
from hardware import firmata_protocol as fp
from hardware.clock import ManualClock, SystemClock
from hardware.emulators.firmata import FirmataEmulator
from hardware.firmata import FirmataBackend
from hardware.player import plan_gait, play
from topo import load
from topo.errors import HardwareError, UsageError
from topo.model import Gait, ServoCalibration

LIZARD = load("lizard")
FAST = {"timeout": 0.1, "connect_timeout": 0.6}
needs_pty = pytest.mark.skipif(not hasattr(os, "openpty"), reason="needs pseudo-terminals")


# -- messages ------------------------------------------------------------------
def test_messages_byte_by_byte():
    assert fp.report_version_query() == b"\xf9"
    assert fp.firmware_query() == b"\xf0\x79\xf7"
    assert fp.capability_query() == b"\xf0\x6b\xf7"
    assert fp.set_pin_mode(13, fp.MODE_SERVO) == b"\xf4\x0d\x04"
    # 544 = 4*128 + 32, 2400 = 18*128 + 96, LSB first.
    assert fp.servo_config(3, 544, 2400) == bytes([0xF0, 0x70, 3, 32, 4, 96, 18, 0xF7])
    assert fp.analog_write(15, 1500) == bytes([0xEF, 1500 & 0x7F, 1500 >> 7])
    assert fp.analog_write(16, 1500) == bytes([0xF0, 0x6F, 16, 1500 & 0x7F, 1500 >> 7, 0xF7])
    assert fp.analog_write(3, 20000) == bytes([0xF0, 0x6F, 3, 20000 & 0x7F, (20000 >> 7) & 0x7F, 20000 >> 14, 0xF7])


@pytest.mark.parametrize("bad", [lambda: fp.seven_bit(1 << 14), lambda: fp.set_pin_mode(128, 1),
                                 lambda: fp.sysex(0x70, b"\x80")])
def test_messages_refuse_what_does_not_fit_seven_bits(bad):
    with pytest.raises(ValueError):
        bad()


def test_decoder_across_reads_and_noise():
    stream = (b"\x05\x06"                          # stray data bytes
              + bytes([0xF9, 2, 5])
              + bytes([0xF0, 0x71, 0x41, 0]) + bytes([0xE3, 1, 2])   # sysex cut short by a command
              + bytes([0xE9, 0x5C, 0x0B])
              + fp.sysex(fp.REPORT_FIRMWARE, bytes([2, 5]) + "Std".encode("utf-16-le")))
    whole = fp.Decoder().feed(stream)
    pieces = fp.Decoder()
    one_by_one = [m for b in stream for m in pieces.feed(bytes([b]))]
    assert whole == one_by_one
    assert [(m.command, m.channel) for m in whole] == [(0xF9, None), (0xE0, 3), (0xE0, 9), (0xF0, None)]
    assert fp.parse_firmware(whole[-1].data) == (2, 5, "Std")
    assert whole[2].data == bytes([0x5C, 0x0B])


@needs_pty
def test_capability_table_of_the_emulated_uno():
    with FirmataEmulator(resets_on_open=False) as emu:
        link = serial.serial_for_url(emu.port, baudrate=57600, timeout=0.02)
        link.write(fp.capability_query())
        deadline, decoder, found = time.monotonic() + 2, fp.Decoder(), []
        while not found and time.monotonic() < deadline:
            found = [m for m in decoder.feed(link.read(64)) if m.data[:1] == bytes([fp.CAPABILITY_RESPONSE])]
        link.close()
    table = fp.parse_capabilities(found[0].data)
    assert len(table) == 20
    assert sorted(p for p, modes in table.items() if fp.MODE_SERVO in modes) == list(range(2, 14))
    assert table[0] == {} and table[9][fp.MODE_SERVO] == 14


# -- backend -------------------------------------------------------------------
@pytest.fixture
def uno():
    started = []

    def make(**options) -> FirmataEmulator:
        emulator = FirmataEmulator(**options).start()
        started.append(emulator)
        return emulator

    yield make
    for emulator in started:
        emulator.close()


@needs_pty
def test_connect_names_the_firmware(uno):
    emu = uno(firmware="StandardFirmata.ino")
    with hardware.open_backend(f"firmata://{emu.port}", **FAST) as host:
        assert host.state["device"] == f"StandardFirmata.ino 2.5 (Firmata 2.5) on {emu.port}"
        assert host.servo_pins == frozenset(range(2, 14))
    assert emu.opens == 1


@needs_pty
def test_full_gait_on_standard_firmata(uno):
    emu = uno()
    walk = plan_gait(LIZARD, "walk")
    with hardware.open_backend("firmata", emu.port, **FAST) as host:
        host.attach(walk.calibrations)
        time.sleep(0.05)
        assert emu.configs == [] and emu.attached == set()   # nothing pulses before the first pose
        assert play(walk, host, ManualClock()).sent == 101
        time.sleep(0.05)
        assert emu.attached == {3, 5, 6, 9}
        assert emu.limits == {3: (544, 2400), 5: (544, 2400), 6: (544, 2400), 9: (544, 2400)}
    time.sleep(0.05)
    pin = {c.channel: c.pin for c in walk.calibrations}
    expected = [(pin[ch], us) for i in range(len(walk)) for ch, us in walk.command(i).items()]
    assert emu.writes == expected
    assert emu.configs == [(3, 544, 2400), (5, 544, 2400), (6, 544, 2400), (9, 544, 2400)]
    assert emu.attached == set()                       # STOP: every pin back to OUTPUT
    assert all(emu.modes[p] == 1 for p in (3, 5, 6, 9))


@needs_pty
def test_extended_analog_for_high_pins(uno):
    emu = uno(board="mega")
    calib = ServoCalibration("R1", 0, 44, min_us=1000, max_us=2000)
    with hardware.open_backend("firmata", emu.port, **FAST) as host:
        host.attach([calib])
        host.move({0: 1234})
        time.sleep(0.05)
        assert emu.writes == [(44, 1234)] and emu.limits == {44: (1000, 2000)}
    assert fp.EXTENDED_ANALOG in bytes(emu.received)


@needs_pty
def test_a_pin_that_cannot_drive_a_servo(uno):
    emu = uno()
    with hardware.open_backend("firmata", emu.port, **FAST) as host, \
            pytest.raises(HardwareError, match=r"pin 17 of R1 cannot drive a servo.*servo pins: 2..13"):
        host.attach([ServoCalibration("R1", 0, 17)])


def test_limits_standard_firmata_cannot_send_are_refused():
    host = hardware.open_backend("firmata:///dev/null", do_not_open=True)
    calib = ServoCalibration("R1", 0, 3, min_us=500, max_us=2500)     # fine for the Servo library...
    problems = host.check([calib])
    assert [text for _, text in problems] == [
        "min_us 500 is below 544 (StandardFirmata sends pulses through Servo.write, which reads values "
        "below 544 as degrees)"]
    assert hardware.open_backend("arduino:///dev/null", do_not_open=True).check([calib]) == []


@needs_pty
def test_why_pulses_below_544_are_refused(uno):
    # ...because StandardFirmata would turn "500 us" into 180 degrees, i.e. 2500 us.
    emu = uno(resets_on_open=False)
    link = serial.serial_for_url(emu.port, baudrate=57600, timeout=1)
    link.write(fp.servo_config(3, 500, 2500) + fp.analog_write(3, 500))
    time.sleep(0.1)
    link.close()
    assert emu.writes == [(3, 2500)]


@needs_pty
def test_board_that_never_answers(uno):
    emu = uno(silent=True)
    host = hardware.open_backend("firmata", emu.port, do_not_open=True, timeout=0.05, connect_timeout=0.3)
    with pytest.raises(HardwareError, match="no Firmata board answered within 0.3 s"):
        host.open()
    assert bytes(emu.received).count(b"\xf9") >= 1


@needs_pty
def test_board_that_does_not_reset_on_open(uno):
    emu = uno(resets_on_open=False)
    with hardware.open_backend("firmata", emu.port, **FAST) as host:
        host.attach(LIZARD.hardware[:1])
        host.move({0: 1500})
    time.sleep(0.05)
    assert emu.opens == 1 and emu.writes == [(3, 1500)]


@needs_pty
def test_board_that_stops_mid_gait_is_noticed_and_stopped(uno):
    # A real-time run: liveness is checked in real time while moving.
    emu = uno(hang_after=40)
    gait = Gait("sway", 1.2, ({"R1": 110.0, "R5": 70.0, "R11": 70.0, "R12": 110.0},
                              {"R1": 115.0, "R5": 75.0, "R11": 65.0, "R12": 105.0}))
    walk = plan_gait(_with_gait(LIZARD, gait), "sway", rate=50)
    host = FirmataBackend(emu.port, timeout=0.05, heartbeat=0.05, connect_timeout=0.6)
    with pytest.raises(HardwareError, match="stopped answering"), host:
        play(walk, host, SystemClock())
    time.sleep(0.05)
    received = bytes(emu.received)
    poses = sum(1 for m in fp.Decoder().feed(received) if m.command == fp.ANALOG_MESSAGE) // 4
    assert poses < len(walk)                       # the gait was cut short, and then:
    assert received.endswith(b"".join(fp.set_pin_mode(p, fp.MODE_OUTPUT) for p in (3, 5, 6, 9)))


def _with_gait(mechanism, gait):
    import dataclasses

    return dataclasses.replace(mechanism, gaits=(gait,))


@needs_pty
def test_unplugged(uno):
    emu = uno()
    with pytest.raises(HardwareError, match="unplugged"), hardware.open_backend("firmata", emu.port, **FAST) as host:
        host.attach(LIZARD.hardware)
        emu.unplug()
        time.sleep(0.05)
        for _ in range(3):
            host.move({0: 1500})


def test_options_are_checked():
    with pytest.raises(UsageError, match="heartbeat must be positive"):
        hardware.open_backend("firmata:///dev/null", do_not_open=True, heartbeat=0)


# -- a board that garbles its replies -----------------------------------------------------

class _Garbled(FirmataEmulator):
    """StandardFirmata whose capability reply is cut after one pin and a half, and whose name is hostile."""

    def _report_firmware(self) -> None:
        name = "Std\x1b[2J\u202e.ino"
        self.send(bytes([0xF0, 0x79, *self.version]) + b"".join(bytes([ord(c) & 0x7F, ord(c) >> 7]) for c in name)
                  + b"\xf7")

    def _capabilities(self) -> None:
        self.send(bytes([0xF0, 0x6C, 0x00, 0x01, 0x7F, 0x04]) + b"\xf7")


def _drive_one_pose(run_cli, board):
    """``topo drive lizard --set R1=120`` against ``board`` (started here, closed after)."""
    board.start()
    try:
        return run_cli("drive", "lizard", "--backend", "firmata", "--port", board.port,
                       "--set", "R1=120", "--timeout", "0.3", "--connect-timeout", "3")
    finally:
        board.close()


def test_a_malformed_reply_is_a_hardware_error_with_the_reason(run_cli):
    board = _Garbled()
    status, out, err = _drive_one_pose(run_cli, board)
    assert (status, out) == (4, "")
    assert err == f"topo: error: {board.port}: malformed reply from the board: truncated CAPABILITY_RESPONSE\n"
    assert board.writes == []


def test_device_text_is_escaped_before_it_is_printed(run_cli):
    class Hostile(FirmataEmulator):
        _report_firmware = _Garbled._report_firmware

    status, out, err = _drive_one_pose(run_cli, Hostile())
    assert status == 0, err
    assert "\x1b" not in out and "\u202e" not in out
    assert "Std\\u001b[2J\\u202e.ino" in out.splitlines()[0]
