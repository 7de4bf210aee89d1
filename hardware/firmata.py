"""The ``firmata`` backend: a board running the stock StandardFirmata.

For users who flashed StandardFirmata from the Arduino IDE (File > Examples >
Firmata) and nothing else. The messages are in
:mod:`hardware.firmata_protocol`; the session goes:

* **Connect** at 57600 baud: send the REPORT_VERSION query every 0.5 s until
  it is answered, for at most ``connect_timeout`` seconds (the board resets
  on open and its bootloader drops what comes first); then the firmware name
  and the capability table (which pins can drive a servo), each answered
  within ``timeout``.
* **Attach** checks the pins against that table and the limits against the
  AVR Servo library, and sends nothing yet: a servo's first SERVO_CONFIG
  (pulse limits) and SET_PIN_MODE SERVO go out in the same write as its first
  pulse. (Attaching starts the Servo library pulsing at 1500 µs at once; a
  linkage should not be shoved to an unsolved pose while it waits.)
* **Move** sends each pulse in microseconds as ANALOG_MESSAGE (pins 0-15) or
  EXTENDED_ANALOG. StandardFirmata passes it to ``Servo.write``, which reads
  values below 544 as *degrees*, so ``min_us`` below 544 is refused.
* **Stop** sets every attached pin to OUTPUT, which detaches its servo and
  drives the pin low.

StandardFirmata acknowledges nothing, has no checksum, no watchdog and no
emergency stop. The host still notices a board that stops answering: while
moving it asks for the version every ``heartbeat`` seconds and gives up with
a HardwareError when no answer comes within ``timeout``.
"""

from __future__ import annotations

import time
from collections.abc import Iterable

from topo.errors import HardwareError
from topo.model import ServoCalibration

from . import firmata_protocol as fp
from .base import Backend
from .calibration import AVR_MIN_PULSE_WIDTH, avr_limit_problems
from .serialport import SerialLink, positive

__all__ = ["FirmataBackend", "QUERY_INTERVAL_S"]

#: Interval between version queries while waiting for the board to boot.
QUERY_INTERVAL_S = 0.5


class FirmataBackend(Backend):
    """StandardFirmata 2.x over a serial port; see the module docstring.

    Parameters
    ----------
    port : str
        Device path or pyserial URL.
    timeout : float
        Seconds to wait for each answer (default 0.5).
    connect_timeout : float
        Seconds to wait for the first version answer (default 5).
    baudrate : int
        Default 57600, as StandardFirmata.
    heartbeat : float
        Seconds between liveness queries while moving (default 0.5).
    """

    name = "firmata"
    needs_port = True
    option_names = ("timeout", "connect_timeout", "baudrate", "heartbeat")

    def __init__(self, port: str | None = None, *, timeout: float = 0.5, connect_timeout: float = 5.0,
                 baudrate: int = fp.BAUDRATE, heartbeat: float = 0.5):
        super().__init__(port)
        self.timeout = positive("timeout", timeout)
        self.connect_timeout = positive("connect_timeout", connect_timeout)
        self.baudrate = int(positive("baudrate", baudrate))
        self.heartbeat = positive("heartbeat", heartbeat)
        self.servo_pins: frozenset[int] = frozenset()
        self._link: SerialLink | None = None
        self._decoder = fp.Decoder()
        self._configured: set[int] = set()       # pins that got their SERVO_CONFIG
        self._last_answer = 0.0
        self._asked: float | None = None          # time of an unanswered version query

    # -- checks ----------------------------------------------------------
    def _limit_problems(self, calibration: ServoCalibration) -> list[str]:
        return avr_limit_problems(calibration, lowest_min=AVR_MIN_PULSE_WIDTH,
                                  reason="StandardFirmata sends pulses through Servo.write, "
                                         "which reads values below 544 as degrees")

    @property
    def _open_link(self) -> SerialLink:
        """The port's link; only called between ``_open`` and ``_close``."""
        if self._link is None:
            raise HardwareError(f"{self.name} backend is not open")
        return self._link

    # -- lifecycle hooks -------------------------------------------------
    def _open(self) -> str:
        assert self.port is not None  # needs_port: the constructor refused none
        self._link = SerialLink(self.port, self.baudrate, self.timeout)
        try:
            major, minor = self._connect()
            firmware = self._ask(fp.firmware_query(), fp.REPORT_FIRMWARE, "firmware name")
            capabilities = self._ask(fp.capability_query(), fp.CAPABILITY_RESPONSE,
                                     "capability query (StandardFirmata 2.2 or later)")
            try:
                fw_major, fw_minor, fw_name = fp.parse_firmware(firmware)
                table = fp.parse_capabilities(capabilities)
            except ValueError as exc:   # a board (or a line) that garbles its replies: a hardware failure
                raise HardwareError(f"{self.port}: malformed reply from the board: {exc}") from None
        except BaseException:
            self._link.close()
            self._link = None
            raise
        self.servo_pins = frozenset(pin for pin, modes in table.items() if fp.MODE_SERVO in modes)
        self._last_answer, self._asked = time.monotonic(), None
        return f"{fw_name or 'Firmata'} {fw_major}.{fw_minor} (Firmata {major}.{minor}) on {self.port}"

    def _attach(self, calibrations: tuple[ServoCalibration, ...]) -> None:
        wrong = [c for c in calibrations if c.pin not in self.servo_pins]
        if wrong:
            raise HardwareError(f"{self.port}: " + "; ".join(
                f"pin {c.pin} of {c.actuator} cannot drive a servo on this board" for c in wrong)
                + f" (servo pins: {_ranges(self.servo_pins)})")
        for calib in calibrations:
            self._configured.discard(calib.pin)

    def _move(self, pulses: dict[int, int]) -> None:
        self._check_alive()
        out = bytearray()
        for ch, us in pulses.items():
            calib = self._attached[ch]
            if calib.pin not in self._configured:
                out += fp.servo_config(calib.pin, calib.min_us, calib.max_us)
                out += fp.set_pin_mode(calib.pin, fp.MODE_SERVO)
            out += fp.analog_write(calib.pin, us)
        self._open_link.write(bytes(out))
        self._configured.update(self._attached[ch].pin for ch in pulses)

    def keepalive(self) -> None:
        """Check that the board still answers (at most every ``heartbeat`` s)."""
        if self._connected:
            self._guard(self._check_alive)

    def _stop(self) -> None:
        pins = sorted({c.pin for c in self._attached.values()} | self._configured)
        self._configured.clear()
        if pins:
            self._open_link.write(b"".join(fp.set_pin_mode(pin, fp.MODE_OUTPUT) for pin in pins))

    def _close(self) -> None:
        link, self._link = self._link, None
        if link is not None:
            link.close()

    # -- protocol --------------------------------------------------------
    def _connect(self) -> tuple[int, int]:
        start = time.monotonic()
        deadline = start + self.connect_timeout
        next_query = start
        while True:
            now = time.monotonic()
            if now >= deadline:
                raise HardwareError(
                    f"{self.port}: no Firmata board answered within {self.connect_timeout:g} s "
                    "(is StandardFirmata flashed, at 57600 baud? the topo sketch needs the arduino backend)")
            if now >= next_query:
                self._open_link.write(fp.report_version_query())
                next_query = now + QUERY_INTERVAL_S
            for message in self._receive(min(next_query, deadline)):
                if message.command == fp.REPORT_VERSION:
                    return message.data[0], message.data[1]

    def _ask(self, query: bytes, reply: int, what: str) -> bytes:
        self._open_link.write(query)
        deadline = time.monotonic() + self.timeout
        while time.monotonic() < deadline:
            for message in self._receive(deadline):
                if message.command == fp.START_SYSEX and message.data[:1] == bytes([reply]):
                    return message.data
        raise HardwareError(f"{self.port}: the board did not answer the {what} within {self.timeout:g} s")

    def _receive(self, deadline: float | None) -> list[fp.Message]:
        """Messages that arrived (waiting until ``deadline`` for some, or not at all)."""
        data = self._open_link.read_available() if deadline is None else self._open_link.read_some(deadline)
        return self._decoder.feed(data)

    def _check_alive(self) -> None:
        now = time.monotonic()
        if any(m.command == fp.REPORT_VERSION for m in self._receive(None)):
            self._last_answer, self._asked = now, None
        if self._asked is not None and now - self._asked > self.timeout:
            raise HardwareError(f"{self.port}: the board stopped answering (no version reply within "
                                f"{self.timeout:g} s)")
        if self._asked is None and now - self._last_answer >= self.heartbeat:
            self._open_link.write(fp.report_version_query())
            self._asked = now


def _ranges(pins: Iterable[int]) -> str:
    """``2..13, 18`` for a set of pins."""
    runs: list[list[int]] = []
    for pin in sorted(pins):
        if runs and pin == runs[-1][1] + 1:
            runs[-1][1] = pin
        else:
            runs.append([pin, pin])
    return ", ".join(f"{a}..{b}" if b > a else f"{a}" for a, b in runs) or "none"
