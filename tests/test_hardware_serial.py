"""The arduino backend on a real pyserial port, against both boards of ``tests/boards.py``.

Every test taking ``board`` runs twice: against the Python emulator of the
sketch, and against the sketch's real firmware in simavr, where the pulses
are measured on the simulated pins (simulated time, picoseconds).
"""

from __future__ import annotations

import functools
import os
import threading
import time

import pytest
from boards import frames, host_words

import hardware
from hardware.arduino import RESENDS, ArduinoBackend
from hardware.clock import ManualClock
from hardware.emulators.avr import PS_PER_US
from hardware.emulators.topo_servo import TopoServoEmulator
from hardware.player import plan_gait, play
from hardware.protocol import checksum, encode, parse
from topo import load
from topo.errors import HardwareError
from topo.model import ServoCalibration

pytestmark = pytest.mark.skipif(not hasattr(os, "openpty"), reason="needs pseudo-terminals")

LIZARD = load("lizard")
FAST = {"timeout": 0.1, "connect_timeout": 0.6}
PINS = {0: 3, 1: 5, 2: 6, 3: 9}            # the lizard's channels and pins
#: A measured pulse matches a commanded one within 1 us plus the timer's 0.5 us.
TOLERANCE_US = 1.5
FRAME_PS = 20_000 * PS_PER_US


@functools.cache
def walk():
    return plan_gait(LIZARD, "walk")


def after_hellos(words: list[str]) -> list[str]:
    """Words after the handshake (a board booting on open sees a HELLO or two more)."""
    assert words and words[0] == "HELLO"
    return words[words.index(next((w for w in words if w != "HELLO"), words[-1])):]


def moves_received(board) -> list[dict[int, int]]:
    return [{int(a.split(":")[0]): int(a.split(":")[1]) for a in f.args}
            for f in frames(board.received()) if f.word == "MOVE"]


def follows(measured: list[float], commanded: list[int]) -> bool:
    """Whether measured widths are commanded ones, in the commanded order (a pose may last several frames)."""
    j = 0
    for width in measured:
        while j < len(commanded) and abs(commanded[j] - width) > TOLERANCE_US:
            j += 1
        if j == len(commanded):
            return False
    return True


def rises_after(trace, pin: int, t: int) -> list[int]:
    return [rise for rise, _ in trace.pulses(pin) if rise > t] + \
        ([trace.edges[pin][-1][0]] if trace.high_at_end(pin) and trace.edges[pin][-1][0] > t else [])


def level_at(trace, pin: int, t: int) -> int:
    return next((level for at, level in reversed(trace.edges.get(pin, [])) if at <= t), 0)


def watchdog_delay(trace, alarm: int) -> float:
    """Milliseconds from the board's last answer to a valid frame to its WATCHDOG alarm."""
    answered = max(t for t, line in trace.lines("tx") if t < alarm and not line.startswith(b"$0,"))
    return (alarm - answered) / PS_PER_US / 1000


def raw_link(board):
    import serial

    return serial.serial_for_url(board.port, baudrate=115200, timeout=2)


def exchange(link, seq: int, *command) -> bytes:
    link.write(encode(seq, *command))
    return link.readline()


# -- handshake and the walk ------------------------------------------------
def test_handshake_then_stop(board):
    b = board()
    with hardware.open_backend(f"arduino://{b.port}", **b.fast) as host:
        assert host.state["device"] == f"topo-servo 1 (12 channels) on {b.port}"
        assert host.channels == 12
    assert after_hellos(host_words(b)) == ["STOP"]
    answers = [f for f in frames(b.sent()) if f.seq]
    assert [(f.word, f.args) for f in answers] == [("OK", ("topo-servo", "1", "12")), ("OK", ())]


def test_handshake_after_the_boot_banner():
    with TopoServoEmulator(boot_s=0.15) as emu:
        with hardware.open_backend(f"arduino://{emu.port}", **FAST) as host:
            assert host.channels == 12
        assert emu.opens == 1                               # the open reset the board once
        assert [w for _, w, _ in emu.frames] == ["HELLO", "STOP"]   # HELLOs sent while it booted were never seen


def test_full_gait_exact_pulses_and_frame_order(board):
    b = board()
    with hardware.open_backend("arduino", b.port, **b.fast) as host:
        assert play(walk(), host, ManualClock()).sent == 101
    expected = [walk().command(i) for i in range(len(walk()))]
    sent = frames(b.received())
    assert after_hellos([f.word for f in sent]) == ["ATTACH"] * 4 + ["WATCHDOG"] + ["MOVE"] * 101 + ["STOP"]
    assert [f.args for f in sent if f.word == "ATTACH"] == [
        ("0", "3", "544", "2400"), ("1", "5", "544", "2400"), ("2", "6", "544", "2400"), ("3", "9", "544", "2400")]
    assert [f.args for f in sent if f.word == "WATCHDOG"] == [("500",)]
    assert moves_received(b) == expected
    seqs = [f.seq for f in sent][len(sent) - 107:]
    assert seqs == list(range(seqs[0], seqs[0] + 107))
    answers = [f for f in frames(b.sent()) if f.seq]
    assert all(f.word == "OK" for f in answers) and [f.seq for f in answers][-107:] == seqs
    if b.kind == "python":
        assert b.emulator.moves == expected and b.emulator.attached == {} and b.emulator.replays == 0
        return
    trace = b.trace()
    stop_at = trace.lines("tx")[-1][0]          # STOP answered: the servos are limp
    for ch, pin in PINS.items():
        pulses = [(t, w) for t, w in trace.pulses(pin) if t < stop_at]
        assert len(pulses) >= 5, "the walk showed on the pin"
        assert follows([w for _, w in pulses], [pose[ch] for pose in expected])
        assert rises_after(trace, pin, stop_at) == []      # STOP: no pulse after it


# -- resends and replays ---------------------------------------------------
def test_checksum_error_is_answered_by_a_resend(board):
    b = board(corrupt_requests=(3,))         # the second ATTACH arrives garbled
    with hardware.open_backend("arduino", b.port, **b.fast) as host:
        host.attach(LIZARD.hardware)
        host.move({0: 1500, 1: 1504, 2: 1508, 3: 1512})
        time.sleep(0.05)                      # a frame or two before STOP
    assert b.received().count(b",ATTACH,1,5,544,2400*") == 2
    answers = [(f.seq, f.word, f.args[:1]) for f in frames(b.sent()) if f.seq]
    assert answers[:4] == [(1, "OK", ("topo-servo",)), (2, "OK", ()), (3, "ERR", ("CHECKSUM",)), (3, "OK", ())]
    if b.kind == "python":
        attaches = [args for _, word, args in b.emulator.frames if word == "ATTACH"]
        assert attaches == [("0", "3", "544", "2400"), ("1", "5", "544", "2400"),
                            ("2", "6", "544", "2400"), ("3", "9", "544", "2400")]
        return
    trace = b.trace()
    for ch, pin in PINS.items():                # every channel attached: the resend was executed
        assert abs(trace.pulses(pin)[0][1] - (1500 + 4 * ch)) <= TOLERANCE_US


def test_garbled_reply_is_no_reply_and_the_board_does_not_execute_twice(board):
    b = board(corrupt_replies=(2,))          # the answer to the first ATTACH is garbled
    with hardware.open_backend("arduino", b.port, **b.fast) as host:
        host.attach(LIZARD.hardware[:1])
        host.move({0: 1500})
        time.sleep(0.05)
    assert after_hellos(host_words(b)) == ["ATTACH", "ATTACH", "WATCHDOG", "MOVE", "STOP"]
    assert [f.seq for f in frames(b.received()) if f.word == "ATTACH"] == [2, 2]   # the same frame again
    if b.kind == "python":
        assert b.emulator.replays == 1 and b.emulator.moves == [{0: 1500}]
    else:
        assert abs(b.trace().pulses(3)[0][1] - 1500) <= TOLERANCE_US


def test_replay_memory_answers_a_repeat_without_executing_it(board):
    # The host resends its last frame when the reply was lost. Between the two,
    # the emergency stop detached the channel: executing the ATTACH again would
    # let the next MOVE pulse; the replay must not.
    b = board(resets_on_open=False)
    link = raw_link(b)
    assert parse(exchange(link, 1, "HELLO")).word == "OK"
    first = exchange(link, 2, "ATTACH", 0, 3, 544, 2400)
    assert parse(first).word == "OK"
    link.write(b"!")
    assert link.readline() == encode(0, "ESTOP")
    assert exchange(link, 2, "ATTACH", 0, 3, 544, 2400) == first       # answered again, from memory
    refused = parse(exchange(link, 3, "MOVE", "0:1500"))
    assert (refused.seq, refused.word, refused.args[:1]) == (3, "ERR", ("CHANNEL",))
    link.close()
    if b.kind == "python":
        assert b.emulator.replays == 1 and b.emulator.pulses == {}
    else:
        trace = b.trace()
        assert trace.pulses(3) == [] and not trace.high_at_end(3)


# -- boards that fail ------------------------------------------------------
def test_board_that_never_answers_fails_fast(board):
    b = board(silent=True)
    host = hardware.open_backend("arduino", b.port, do_not_open=True, timeout=0.05, connect_timeout=0.3)
    with pytest.raises(HardwareError, match="no topo-servo board answered within 0.3 s"):
        host.open()
    assert host.state["connected"] is False
    assert b.received().count(b"HELLO") >= 1


@pytest.mark.slow
def test_board_that_stops_mid_gait_gets_the_emergency_stop(board):
    b = board(hang_after=20)
    timeout = b.fast["timeout"]
    host = hardware.open_backend("arduino", b.port, timeout=timeout, connect_timeout=b.fast["connect_timeout"])
    with pytest.raises(HardwareError, match=f"no valid reply to MOVE after {1 + RESENDS} tries"), host:
        play(walk(), host, ManualClock())
    time.sleep(0.05)
    tail = b.received().rsplit(b"MOVE", 1)[1]
    assert b"!" in tail                        # the link was down: '!' rather than STOP
    assert "stopped answering" in host.state["last_error"]
    moves = [f.seq for f in frames(b.received()) if f.word == "MOVE"]
    assert len(set(moves)) == 15 and moves.count(moves[-1]) == 1 + RESENDS   # 14 answered, the 15th tried 4 times
    if b.kind == "python":
        assert len(b.emulator.moves) == 20 - 6         # HELLO, 4 ATTACH, WATCHDOG, then 14 MOVEs
        return
    # The line was cut: the '!' never arrived; the board's own watchdog (500 ms) detached the servos.
    trace = b.trace()
    assert trace.link[-1][1] == 0
    alarm = [t for t, line in trace.lines("tx", start=True) if line == encode(0, "WATCHDOG")]
    assert len(alarm) == 1
    assert watchdog_delay(trace, alarm[0]) == pytest.approx(500, abs=1.5)
    for pin in PINS.values():
        assert trace.pulses(pin) and rises_after(trace, pin, alarm[0]) == [] and not trace.high_at_end(pin)


def test_unplugged_mid_gait(board):
    b = board()
    unplugged = threading.Event()

    class UnplugClock(ManualClock):
        def sleep(self, seconds):
            super().sleep(seconds)
            if self.now() > 0.5 and not unplugged.is_set():
                unplugged.set()
                b.unplug()
                time.sleep(0.05)

    with pytest.raises(HardwareError, match="unplugged|stopped answering"), \
            hardware.open_backend("arduino", b.port, **b.fast) as host:
        play(walk(), host, UnplugClock())
    assert 0 < len(moves_received(b)) < len(walk())


def test_a_port_that_cannot_open():
    with pytest.raises(HardwareError, match="cannot open port /dev/nonexistent-topo"):
        hardware.open_backend("arduino:///dev/nonexistent-topo", **FAST)


def test_board_that_did_not_reset_cannot_replay_an_old_session():
    # An old host left seq 2 in the board's replay memory; our ATTACH is seq 2 too.
    with TopoServoEmulator(resets_on_open=False, old_session=True) as emu:
        assert emu.attached == {0: (3, 600, 2400)}
        with hardware.open_backend("arduino", emu.port, **FAST) as host:
            host.attach([ServoCalibration("R1", 0, 3)])
            assert emu.attached == {0: (3, 544, 2400)}
        assert emu.opens == 1 and emu.replays == 0
        assert emu.frames[:2] == [(1, "HELLO", ()), (2, "ATTACH", ("0", "3", "544", "2400"))]


def test_device_refusal_keeps_the_link_and_stops_cleanly(board):
    b = board()                                # an UNO has no pin 20
    host = hardware.open_backend("arduino", b.port, **b.fast)
    with pytest.raises(HardwareError, match="refused ATTACH: PIN"), host:
        host.attach([ServoCalibration("R1", 0, 20)])
    assert host_words(b)[-1] == "STOP"         # an orderly STOP, not the emergency byte
    assert b"!" not in b.received()


def test_long_error_replies_are_whole(board):
    b = board(resets_on_open=False)
    link = raw_link(b)
    assert parse(exchange(link, 1, "HELLO")).word == "OK"
    refused = parse(exchange(link, 2, "ATTACH", 0, 3, 550, 2400))   # 550 is not 544 - 4k
    link.close()
    assert (refused.seq, refused.word, refused.args[0]) == (2, "ERR", "RANGE")
    if b.kind == "avr":
        assert refused.args[1] == "limits must be min 36..1056 and max 1892..2912 in steps of 4 us"


def test_a_carriage_return_does_not_count_toward_the_line_limit(board):
    b = board(resets_on_open=False)
    link = raw_link(b)
    assert parse(exchange(link, 1, "HELLO")).word == "OK"

    def frame_of(length: int, seq: int) -> bytes:   # "$<seq>,<word>*XX\n" of `length` bytes
        word = "X" * (length - len(f"${seq},*XX\n"))
        body = f"{seq},{word}"
        return f"${body}*{checksum(body)}".encode()

    assert len(frame_of(120, 2) + b"\n") == 120
    link.write(frame_of(120, 2) + b"\r\n")
    longest = parse(link.readline())
    assert (longest.seq, longest.word, longest.args[0]) == (2, "ERR", "UNKNOWN")   # read whole: a frame
    link.write(frame_of(121, 3) + b"\r\n")
    too_long = parse(link.readline())
    link.close()
    assert (too_long.seq, too_long.word, too_long.args[0]) == (0, "ERR", "SYNTAX")


# -- watchdog and emergency stop -------------------------------------------
def test_unsolicited_watchdog_ends_the_session():
    with TopoServoEmulator() as emu, hardware.open_backend("arduino", emu.port, **FAST) as host:
        host.attach(LIZARD.hardware[:1])
        emu.send(encode(0, "WATCHDOG"))       # as if the board's watchdog fired
        with pytest.raises(HardwareError, match="watchdog detached the servos"):
            host.move({0: 1500})


@pytest.mark.slow
def test_idle_host_keeps_the_watchdog_fed(board):
    b = board()
    with hardware.open_backend("arduino", b.port, watchdog_ms=120, **b.fast) as host:
        host.attach(LIZARD.hardware[:1])
        host.move({0: 1500})
        time.sleep(0.5)                       # four watchdog periods without a command
        host.move({0: 1600})
        time.sleep(0.05)
    assert encode(0, "WATCHDOG") not in b.sent()
    assert host_words(b).count("PING") >= 3
    assert moves_received(b) == [{0: 1500}, {0: 1600}]
    if b.kind == "avr":
        widths = [w for _, w in b.trace().pulses(3)]
        assert abs(widths[-1] - 1600) <= TOLERANCE_US and all(min(abs(w - 1500), abs(w - 1600)) <= TOLERANCE_US
                                                              for w in widths)


def test_board_watchdog_detaches_when_the_host_goes_silent(board):
    b = board(resets_on_open=False)
    link = raw_link(b)
    for seq, command in enumerate([("HELLO",), ("ATTACH", 0, 3, 544, 2400), ("WATCHDOG", 500),
                                   ("MOVE", "0:1500")], start=1):
        assert parse(exchange(link, seq, *command)).word == "OK"
    assert link.readline() == encode(0, "WATCHDOG")
    link.close()
    if b.kind == "python":
        assert b.emulator.watchdog_fired == 1 and b.emulator.attached == {}
        return
    trace = b.trace()                          # in simulated time: the firmware's own clock
    alarm = [t for t, line in trace.lines("tx", start=True) if line == encode(0, "WATCHDOG")][0]
    assert watchdog_delay(trace, alarm) == pytest.approx(500, abs=1.5)
    pulses = trace.pulses(3)
    assert len(pulses) >= 24                   # pulsed every 20 ms until then
    assert all(abs(w - 1500) <= TOLERANCE_US for _, w in pulses)
    assert pulses[-1][0] > alarm - FRAME_PS and rises_after(trace, 3, alarm) == []


def test_emergency_stop_byte(board):
    b = board()
    with hardware.open_backend("arduino", b.port, **b.fast) as host:
        host.attach(LIZARD.hardware)
        host.move({0: 1500, 1: 1500, 2: 1500, 3: 1500})
        time.sleep(0.1)
        assert isinstance(host, ArduinoBackend)
        assert host.emergency_stop() is True  # confirmed by $0,ESTOP
        assert host.state["attached"] == []
        if b.kind == "python":
            assert b.emulator.estops == 1 and b.emulator.attached == {}
        time.sleep(0.05)
        host.attach(LIZARD.hardware[:1])      # and the session goes on
        host.move({0: 1400})
        time.sleep(0.05)
    assert moves_received(b)[-1] == {0: 1400}
    if b.kind == "python":
        return
    trace = b.trace()
    stopped = next(t for t, line in trace.lines("tx", start=True) if line == encode(0, "ESTOP"))
    again = next(t for t, line in trace.lines("rx") if b",MOVE,0:1400*" in line)
    for pin in PINS.values():
        assert abs(trace.pulses(pin)[0][1] - 1500) <= TOLERANCE_US
        assert [t for t in rises_after(trace, pin, stopped) if t < again] == []   # no pulse after '!'
        assert level_at(trace, pin, stopped + FRAME_PS) == 0                      # low within one frame
    assert abs(trace.pulses(3)[-1][1] - 1400) <= TOLERANCE_US


def test_the_pinger_thread_ends_with_the_backend():
    with TopoServoEmulator() as emu:
        before = threading.active_count()
        with hardware.open_backend("arduino", emu.port, **FAST) as host:
            host.attach(LIZARD.hardware[:1])
            assert threading.active_count() == before + 1
        assert threading.active_count() == before


@pytest.mark.slow
def test_close_and_open_again(board):
    b = board()
    host = hardware.open_backend("arduino", b.port, watchdog_ms=120, **b.fast)
    for session in range(2):
        with host:
            host.attach(LIZARD.hardware[:1])
            host.move({0: 1500 + session})
            time.sleep(0.3)                   # the pinger of this session feeds the watchdog
            host.move({0: 1600 + session})
    assert host_words(b).count("STOP") == 2
    assert encode(0, "WATCHDOG") not in b.sent()
    assert moves_received(b)[-2:] == [{0: 1501}, {0: 1601}]
    if b.kind == "python":
        assert b.emulator.opens == 2 and b.emulator.watchdog_fired == 0
