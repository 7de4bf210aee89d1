"""An emulator of StandardFirmata 2.5 with the AVR Servo library, for servo hosts.

Written from the Firmata 2.x protocol and from what StandardFirmata does
with each message, independently of :mod:`hardware.firmata_protocol`:

* on boot it sends REPORT_VERSION (``F9 02 05``) and the firmware name;
* REPORT_VERSION, REPORT_FIRMWARE and CAPABILITY_QUERY are answered (an UNO:
  digital pins 2..19, servo on 2..13; ``board="mega"``: servo on 2..49);
* SERVO_CONFIG detaches the pin's servo if attached, attaches it with the
  given limits and sets the pin mode to SERVO;
* SET_PIN_MODE SERVO attaches with the default limits if not attached; any
  other mode detaches the servo (OUTPUT also drives the pin low);
* ANALOG_MESSAGE and EXTENDED_ANALOG on a SERVO pin call ``Servo.write``:
  values below 544 are degrees (0..180 mapped onto the limits), others
  microseconds clamped to the limits the library stored. Those limits are
  kept as the library keeps them: ``int8_t((544 - min) / 4)`` and
  ``int8_t((2400 - max) / 4)``, truncated and wrapped.

Faults: ``silent`` (never answers: not a Firmata board), ``hang_after``
(process that many messages, then hang), ``resets_on_open`` and ``boot_s``
as for the topo-servo emulator.

Attributes after a session: ``writes`` (every pulse the servos were given,
``(pin, us)``), ``configs`` (every SERVO_CONFIG, ``(pin, min, max)``),
``modes`` (pin -> mode), ``attached`` (pins whose servo is pulsing) and
``limits`` (pin -> the limits the library stored).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

from . import PtyDevice

__all__ = ["FirmataEmulator"]

_BOARDS = {
    # total pins, digital pins, servo pins, pwm pins, analog pins
    "uno": (20, range(2, 20), range(2, 14), (3, 5, 6, 9, 10, 11), range(14, 20)),
    "mega": (70, range(2, 70), range(2, 50), tuple(range(2, 14)) + (44, 45, 46), range(54, 70)),
}
_INPUT, _OUTPUT, _ANALOG, _PWM, _SERVO = 0, 1, 2, 3, 4
_MIN_PULSE_WIDTH, _MAX_PULSE_WIDTH, _DEFAULT_PULSE_WIDTH = 544, 2400, 1500


def _int8(value: int) -> int:
    return (value + 128) % 256 - 128


def _c_div(a: int, b: int) -> int:
    q = abs(a) // abs(b)
    return q if (a >= 0) == (b > 0) else -q


def _arduino_map(x: int, in_lo: int, in_hi: int, out_lo: int, out_hi: int) -> int:
    return _c_div((x - in_lo) * (out_hi - out_lo), in_hi - in_lo) + out_lo


@dataclass
class _Servo:
    """One ``Servo`` object of the AVR library (its stored limits and pulse)."""

    min8: int = 0
    max8: int = 0
    us: int = _DEFAULT_PULSE_WIDTH

    @property
    def lo(self) -> int:
        return _MIN_PULSE_WIDTH - self.min8 * 4

    @property
    def hi(self) -> int:
        return _MAX_PULSE_WIDTH - self.max8 * 4

    def attach(self, lo: int = _MIN_PULSE_WIDTH, hi: int = _MAX_PULSE_WIDTH) -> None:
        self.min8 = _int8(_c_div(_MIN_PULSE_WIDTH - lo, 4))
        self.max8 = _int8(_c_div(_MAX_PULSE_WIDTH - hi, 4))

    def write(self, value: int) -> int:
        if value < _MIN_PULSE_WIDTH:
            value = _arduino_map(max(0, min(180, value)), 0, 180, self.lo, self.hi)
        self.us = max(self.lo, min(self.hi, value))
        return self.us


class FirmataEmulator(PtyDevice):
    """StandardFirmata on a pseudo-terminal; see the module docstring."""

    def __init__(self, *, board: str = "uno", boot_s: float = 0.05, resets_on_open: bool = True,
                 silent: bool = False, hang_after: int | None = None,
                 firmware: str = "StandardFirmata.ino", version: tuple[int, int] = (2, 5)):
        super().__init__()
        self.total, self.digital, self.servo_pins, self.pwm, self.analog = _BOARDS[board]
        self.boot_s = boot_s
        self.resets_on_open = resets_on_open
        self.silent = silent
        self.hang_after = hang_after
        self.firmware = firmware
        self.version = version
        self.writes: list[tuple[int, int]] = []
        self.configs: list[tuple[int, int, int]] = []
        self.modes: dict[int, int] = {}
        self.attached: set[int] = set()
        self.servos: dict[int, _Servo] = {}
        self.handled = 0
        self._message = bytearray()
        self._booted_at = time.monotonic()
        self._banner_due = False
        self._system_reset()

    @property
    def limits(self) -> dict[int, tuple[int, int]]:
        return {pin: (s.lo, s.hi) for pin, s in self.servos.items() if pin in self.attached}

    @property
    def hung(self) -> bool:
        return self.hang_after is not None and self.handled >= self.hang_after

    # -- PtyDevice hooks ---------------------------------------------------
    def on_open(self) -> None:
        if self.resets_on_open:
            self._system_reset()
            self._message.clear()
            self._booted_at = time.monotonic() + self.boot_s
            self._banner_due = True

    def tick(self, now: float) -> None:
        if self._banner_due and now >= self._booted_at and not self.silent:
            self._banner_due = False
            self._report_version()
            self._report_firmware()

    def on_bytes(self, data: bytes) -> None:
        now = time.monotonic()
        # before the banner the firmware has not started: what arrives is the bootloader's, even when this
        # thread, slowed by a loaded machine, reads it only after boot_s
        if now < self._booted_at or self._banner_due or self.silent:
            return
        for byte in data:
            if self.hung:
                return
            msg = self._message
            if byte & 0x80:
                if msg[:1] == b"\xf0" and byte == 0xF7:
                    self._handle(bytes(msg) + b"\xf7")
                    msg.clear()
                    continue
                msg[:] = bytes([byte])
            elif msg:
                msg.append(byte)
            else:
                continue                               # stray data byte
            if msg[0] != 0xF0 and len(msg) == self._length(msg[0]):
                self._handle(bytes(msg))
                msg.clear()

    # -- StandardFirmata ---------------------------------------------------
    @staticmethod
    def _length(command: int) -> int:
        if command in (0xF9, 0xFF):
            return 1
        if 0xC0 <= command <= 0xDF:
            return 2
        return 3                                       # 0x90, 0xE0, 0xF4 and the unknown

    def _system_reset(self) -> None:
        for pin in list(self.attached):
            self._detach(pin)
        self.modes = {pin: (_ANALOG if pin in self.analog else _OUTPUT) for pin in self.digital}

    def _detach(self, pin: int) -> None:
        self.attached.discard(pin)

    def _report_version(self) -> None:
        self.send(bytes([0xF9, *self.version]))

    def _report_firmware(self) -> None:
        name = b"".join(bytes([ord(c) & 0x7F, ord(c) >> 7]) for c in self.firmware)
        self.send(bytes([0xF0, 0x79, *self.version]) + name + b"\xf7")

    def _capabilities(self) -> None:
        out = bytearray([0xF0, 0x6C])
        for pin in range(self.total):
            if pin in self.digital:
                out += bytes([_INPUT, 1, _OUTPUT, 1, 0x0B, 1])
            if pin in self.analog:
                out += bytes([_ANALOG, 10])
            if pin in self.pwm:
                out += bytes([_PWM, 8])
            if pin in self.servo_pins:
                out += bytes([_SERVO, 14])
            out.append(0x7F)
        out.append(0xF7)
        self.send(bytes(out))

    def _handle(self, msg: bytes) -> None:
        self.handled += 1
        command = msg[0]
        if command == 0xF9:
            self._report_version()
        elif command == 0xFF:
            self._system_reset()
        elif command == 0xF4:
            self._set_pin_mode(msg[1], msg[2])
        elif command & 0xF0 == 0xE0:
            self._analog_write(command & 0x0F, msg[1] | msg[2] << 7)
        elif command == 0xF0 and len(msg) >= 3:
            self._sysex(msg[1], msg[2:-1])

    def _sysex(self, command: int, data: bytes) -> None:
        if command == 0x79:
            self._report_firmware()
        elif command == 0x6B:
            self._capabilities()
        elif command == 0x70 and len(data) > 4:
            pin, lo, hi = data[0], data[1] | data[2] << 7, data[3] | data[4] << 7
            self.configs.append((pin, lo, hi))
            if pin in self.servo_pins:
                self._detach(pin)
                self.servos.setdefault(pin, _Servo()).attach(lo, hi)
                self.attached.add(pin)
                self._set_pin_mode(pin, _SERVO)
        elif command == 0x6F and len(data) > 1:
            value = 0
            for i, part in enumerate(data[1:4]):
                value |= part << (7 * i)
            self._analog_write(data[0], value)

    def _set_pin_mode(self, pin: int, mode: int) -> None:
        if pin in self.attached and mode != _SERVO:
            self._detach(pin)
        if mode == _SERVO:
            if pin in self.servo_pins:
                if pin not in self.attached:
                    self.servos.setdefault(pin, _Servo()).attach()
                    self.attached.add(pin)
                self.modes[pin] = _SERVO
        elif pin in self.digital:
            self.modes[pin] = mode

    def _analog_write(self, pin: int, value: int) -> None:
        if self.modes.get(pin) == _SERVO and pin in self.attached:
            self.writes.append((pin, self.servos[pin].write(value)))
