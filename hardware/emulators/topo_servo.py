"""An emulator of the topo sketch, written from serial-protocol.md.

It behaves as ``hardware/firmware/topo_servo/topo_servo.ino`` on an UNO:
12 channels on digital pins 2..19, limits checked as the AVR Servo library
can store them, replay memory, watchdog, ``!`` emergency stop, banner after
boot. It parses frames itself (deliberately not with
:mod:`hardware.protocol`), so a mistake in the host's encoder shows up as an
error here instead of being agreed with.

Faults to test the host with, all optional:

``resets_on_open``
    reboot (detach all, forget the replay memory, ignore input for
    ``boot_s``, then send ``READY``) each time the host opens the port, as
    an UNO does on DTR; False models a board that keeps running.
``silent``
    never say anything (a board without the sketch).
``hang_after``
    answer that many frames, then hang: read but neither execute nor answer.
``corrupt_requests``, ``corrupt_replies``
    1-based indices of host frames to garble on the way in (one bit
    flipped: the board sees a checksum error) or replies to garble on the
    way out (the host must treat them as no reply).
``old_session``
    start as if an earlier host left channel 0 attached and seq 2 in the
    replay memory (with ``resets_on_open=False``: the board that does not
    reset).

Attributes after a session: ``frames`` (every executed host frame as
``(seq, word, args)``), ``moves`` (every executed MOVE as ``{ch: us}``),
``attached`` (``{ch: (pin, min_us, max_us)}``), ``pulses``, ``replays``,
``estops``, ``watchdog_fired``.
"""

from __future__ import annotations

import time

from . import PtyDevice

__all__ = ["TopoServoEmulator"]

_MAX_LINE = 120


def _xor(body: bytes) -> int:
    value = 0
    for byte in body:
        value ^= byte
    return value


def _frame(seq: int, *fields: object) -> bytes:
    body = ",".join([str(seq), *map(str, fields)]).encode("ascii")
    return b"$" + body + b"*" + f"{_xor(body):02X}".encode("ascii") + b"\n"


def _storable(us: int, reference: int) -> bool:
    # Servo::attach keeps int8_t((reference - us) / 4), C division: exact only in steps of 4.
    diff = reference - us
    return diff % 4 == 0 and -128 <= diff // 4 <= 127


class TopoServoEmulator(PtyDevice):
    """The topo sketch on a pseudo-terminal; see the module docstring."""

    def __init__(self, *, channels: int = 12, pins: range = range(2, 20), boot_s: float = 0.05,
                 resets_on_open: bool = True, silent: bool = False, hang_after: int | None = None,
                 corrupt_requests: tuple[int, ...] = (), corrupt_replies: tuple[int, ...] = (),
                 old_session: bool = False):
        super().__init__()
        self.channels = channels
        self.pins = pins
        self.boot_s = boot_s
        self.resets_on_open = resets_on_open
        self.silent = silent
        self.hang_after = hang_after
        self.corrupt_requests = set(corrupt_requests)
        self.corrupt_replies = set(corrupt_replies)
        self.frames: list[tuple[int, str, tuple[str, ...]]] = []
        self.moves: list[dict[int, int]] = []
        self.attached: dict[int, tuple[int, int, int]] = {}
        self.pulses: dict[int, int] = {}
        self.replays = 0
        self.estops = 0
        self.watchdog_fired = 0
        self.watchdog_ms = 0
        self._line: bytearray | None = None            # the frame being read, from its '$'
        self._overflow = False
        self._lines_in = 0
        self._replies_out = 0
        self._answered = 0
        self._last_seq = 0
        self._last_reply = b""
        self._booted_at: float | None = time.monotonic()   # powered up already
        self._banner_due = False
        self._last_valid = time.monotonic()
        if old_session:
            self.attached[0] = (3, 600, 2400)
            self._last_seq = 2
            self._last_reply = _frame(2, "OK")

    # -- PtyDevice hooks ---------------------------------------------------
    def on_open(self) -> None:
        if self.resets_on_open:
            self._reboot()

    def on_bytes(self, data: bytes) -> None:
        now = time.monotonic()
        for byte in data:
            # the bootloader drops it: before the sketch's READY it has not started, even when this thread,
            # slowed by a loaded machine, reads the byte only after boot_s
            if self._booted_at is None or now < self._booted_at or (self._banner_due and not self.silent):
                continue
            if self.hung:
                continue
            if byte == 0x21:                             # '!': emergency stop, anywhere
                self._detach_all()
                self._line = None
                self.estops += 1
                self.send(_frame(0, "ESTOP"))
            elif byte == 0x24:                           # '$' starts a frame, dropping a partial one
                self._line, self._overflow = bytearray(b"$"), False
            elif self._line is None:
                continue                                 # noise between frames
            elif byte == 0x0A:
                line, overflow = bytes(self._line), self._overflow
                self._line = None
                self._on_line(line.rstrip(b"\r"), overflow, now)
            elif len(self._line) < _MAX_LINE - 1 or (byte == 0x0D and len(self._line) == _MAX_LINE - 1):
                self._line.append(byte)                  # a '\r' before the '\n' does not count
            else:
                self._overflow = True

    def tick(self, now: float) -> None:
        if self._booted_at is not None and self._banner_due and now >= self._booted_at and not self.silent:
            self._banner_due = False
            self.send(_frame(0, "READY", "topo-servo", 1, self.channels))
        if (self.watchdog_ms and self.attached and not self.hung
                and (now - self._last_valid) * 1000 > self.watchdog_ms):
            self._detach_all()
            self.watchdog_fired += 1
            self.send(_frame(0, "WATCHDOG"))

    # -- the sketch --------------------------------------------------------
    @property
    def hung(self) -> bool:
        return self.hang_after is not None and self._answered >= self.hang_after

    def _reboot(self) -> None:
        self._detach_all()
        self.watchdog_ms = 0
        self._last_seq, self._last_reply = 0, b""
        self._line = None
        self._booted_at = time.monotonic() + self.boot_s
        self._banner_due = True

    def _detach_all(self) -> None:
        self.attached.clear()
        self.pulses.clear()

    def _answer(self, seq: int, fields: tuple[object, ...], executed: bool = False) -> None:
        reply = _frame(seq, *fields)
        if executed:                                     # only executed frames are replayed
            self._last_seq, self._last_reply = seq, reply
        self._answered += 1
        self._replies_out += 1
        if self._replies_out in self.corrupt_replies:
            reply = reply[:-3] + (b"00" if reply[-3:-1] != b"00" else b"11") + b"\n"
        self.send(reply)

    def _on_line(self, line: bytes, overflow: bool, now: float) -> None:
        if not line:
            return
        self._lines_in += 1
        if self._lines_in in self.corrupt_requests and len(line) > 4:
            line = line[:-4] + bytes([line[-4] ^ 0x01]) + line[-3:]   # noise in the last field
        if self.silent:
            return
        if overflow or len(line) < 4 or line[-3:-2] != b"*":
            self._answer(0, ("ERR", "SYNTAX", "not a frame"))
            return
        body, given = line[1:-3], line[-2:]
        fields = body.split(b",")
        seq = int(fields[0]) if fields[0].isdigit() and 1 <= int(fields[0]) <= 65535 else 0
        try:
            checksum_ok = int(given, 16) == _xor(body)
        except ValueError:
            checksum_ok = False
        if not checksum_ok:
            self._answer(seq, ("ERR", "CHECKSUM"))
            return
        if not seq or len(fields) < 2:
            self._answer(0, ("ERR", "SYNTAX", "no seq or word"))
            return
        self._last_valid = now
        word = fields[1].decode("ascii", "replace")
        args = tuple(f.decode("ascii", "replace") for f in fields[2:])
        if word != "HELLO" and seq == self._last_seq:
            self.replays += 1
            self._answered += 1
            self.send(self._last_reply)
            return
        self.frames.append((seq, word, args))
        self._answer(seq, self._execute(word, args), executed=True)

    def _execute(self, word: str, args: tuple[str, ...]) -> tuple[object, ...]:
        def numbers(count: int) -> list[int] | None:
            if len(args) != count or not all(a.isdigit() for a in args):
                return None
            return [int(a) for a in args]

        if word == "HELLO":
            self._last_seq = 0
            return ("OK", "topo-servo", 1, self.channels)
        if word == "ATTACH":
            values = numbers(4)
            if values is None:
                return ("ERR", "SYNTAX", "ATTACH needs ch pin min max")
            ch, pin, lo, hi = values
            if ch >= self.channels:
                return ("ERR", "CHANNEL", f"no channel {ch}")
            if pin not in self.pins or any(p == pin for c, (p, _, _) in self.attached.items() if c != ch):
                return ("ERR", "PIN", f"pin {pin}")
            if not (lo < hi and _storable(lo, 544) and _storable(hi, 2400)):
                return ("ERR", "RANGE", f"limits {lo}..{hi}")
            self.attached[ch] = (pin, lo, hi)
            self.pulses.pop(ch, None)
            return ("OK",)
        if word == "DETACH":
            values = numbers(1)
            if values is None:
                return ("ERR", "SYNTAX", "DETACH needs ch")
            if values[0] not in self.attached:
                return ("ERR", "CHANNEL", f"channel {values[0]} not attached")
            del self.attached[values[0]]
            self.pulses.pop(values[0], None)
            return ("OK",)
        if word == "MOVE":
            pose = {}
            for arg in args:
                channel, sep, width = arg.partition(":")
                if not (sep and channel.isdigit() and width.isdigit()):
                    return ("ERR", "SYNTAX", "MOVE needs ch:us")
                pose[int(channel)] = int(width)
            if not pose:
                return ("ERR", "SYNTAX", "MOVE needs ch:us")
            for ch, us in pose.items():
                if ch not in self.attached:
                    return ("ERR", "CHANNEL", f"channel {ch} not attached")
                _, lo, hi = self.attached[ch]
                if not lo <= us <= hi:
                    return ("ERR", "RANGE", f"{us} outside {lo}..{hi}")
            self.pulses.update(pose)
            self.moves.append(pose)
            return ("OK",)
        if word == "WATCHDOG":
            values = numbers(1)
            if values is None:
                return ("ERR", "SYNTAX", "WATCHDOG needs ms")
            self.watchdog_ms = values[0]
            return ("OK",)
        if word == "PING":
            return ("OK",)
        if word == "STOP":
            self._detach_all()
            return ("OK",)
        return ("ERR", "UNKNOWN", word[:20] or "empty")
