"""The ``arduino`` backend: a board running the topo sketch, over ``topo-servo``.

The sketch (``hardware/firmware/topo_servo/topo_servo.ino``) and this host
follow serial-protocol.md (the wire format is in :mod:`hardware.protocol`):

* **Handshake.** Opening the port resets most boards; the host does not
  assume a delay: it sends ``HELLO`` at once and every 0.5 s (and right after
  a ``READY`` banner) until one is answered ``OK,topo-servo,1,<channels>``,
  for at most ``connect_timeout`` seconds. ``HELLO`` also clears the board's
  replay memory, so a board that did not reset cannot replay an old session.
* **One frame in flight.** Each command waits for its reply for at most
  ``timeout`` seconds. ``ERR,CHECKSUM`` or ``ERR,SYNTAX`` (also with seq 0),
  a garbled reply or silence make the host resend the same frame (same seq:
  the board answers a repeat without executing it twice), at most 3 times;
  then the link is declared down with a :class:`~topo.errors.HardwareError`.
* **Watchdog.** After attaching, the host sets ``WATCHDOG`` (default
  500 ms) and a background thread sends ``PING`` whenever the host has been
  silent for half of it, so an idle program keeps its servos and a dead one
  loses them.
* **Stop.** :meth:`~hardware.base.Backend.stop` sends ``STOP``; on a link
  that is down (or when ``STOP`` is not answered) it sends the emergency
  stop byte ``!`` instead.

Unsolicited ``READY`` (the board rebooted), ``WATCHDOG`` and ``ESTOP`` end
the session with a HardwareError: the board has detached its servos.
"""

from __future__ import annotations

import threading
import time

from topo.errors import HardwareError, UsageError
from topo.model import ServoCalibration

from . import protocol
from .base import Backend
from .protocol import Frame, FrameError
from .serialport import SerialLink, positive

__all__ = ["ArduinoBackend", "RESENDS", "HELLO_INTERVAL_S"]

#: Resends of one frame after a checksum error, a garbled reply or silence.
RESENDS = 3
#: Interval between HELLOs while waiting for the board.
HELLO_INTERVAL_S = 0.5

_RESEND = object()   # marker: the board asked for the frame again
_RESENDABLE = ("CHECKSUM", "SYNTAX")
_UNSOLICITED = {
    "READY": "the board restarted (power or USB glitch?) and detached its servos",
    "WATCHDOG": "the board's watchdog detached the servos (the host was silent too long)",
    "ESTOP": "emergency stop on the board: servos detached",
}


class _BoardSaid(HardwareError):
    """The board answered with a refusal or an alarm: the link itself works."""


class ArduinoBackend(Backend):
    """The topo sketch over a serial port; see the module docstring.

    Parameters
    ----------
    port : str
        Device path or pyserial URL.
    timeout : float
        Seconds to wait for each reply (default 0.5).
    connect_timeout : float
        Seconds to wait for the handshake (default 5).
    baudrate : int
        Default 115200, as the sketch.
    watchdog_ms : int
        Board watchdog set before the first move (default 500; 0 turns it off).
    """

    name = "arduino"
    needs_port = True
    option_names = ("timeout", "connect_timeout", "baudrate", "watchdog_ms")

    def __init__(self, port: str | None = None, *, timeout: float = 0.5, connect_timeout: float = 5.0,
                 baudrate: int = protocol.BAUDRATE, watchdog_ms: int = 500):
        super().__init__(port)
        self.timeout = positive("timeout", timeout)
        self.connect_timeout = positive("connect_timeout", connect_timeout)
        self.baudrate = int(positive("baudrate", baudrate))
        if not 0 <= int(watchdog_ms) <= 60_000:
            raise UsageError(f"watchdog_ms must be within 0..60000, got {watchdog_ms!r}")
        self.watchdog_ms = int(watchdog_ms)
        self.channels = 0
        self._link: SerialLink | None = None
        self._seq = 0
        self._healthy = False
        self._down: str | None = None          # why the link is down
        self._last_sent = 0.0
        self._lock = threading.RLock()          # one frame in flight, pinger included
        self._quit = threading.Event()
        self._pinger: threading.Thread | None = None

    @property
    def _open_link(self) -> SerialLink:
        """The port's link; only called between ``_open`` and ``_close``."""
        if self._link is None:
            raise HardwareError(f"{self.name} backend is not open")
        return self._link

    # -- lifecycle hooks -------------------------------------------------
    def _open(self) -> str:
        self._quit.clear()                      # reopened after a close
        assert self.port is not None  # needs_port: the constructor refused none
        self._link = SerialLink(self.port, self.baudrate, self.timeout)
        try:
            name, version, channels = self._handshake()
        except BaseException:
            self._link.close()
            self._link = None
            raise
        self.channels = channels
        self._healthy, self._down = True, None
        return f"{name} {version} ({channels} channels) on {self.port}"

    def _attach(self, calibrations: tuple[ServoCalibration, ...]) -> None:
        beyond = [c for c in calibrations if c.channel >= self.channels]
        if beyond:
            raise HardwareError("the board has channels 0.." f"{self.channels - 1}; " + ", ".join(
                f"{c.actuator} is on channel {c.channel}" for c in beyond))
        for calib in calibrations:
            self._command("ATTACH", calib.channel, calib.pin, calib.min_us, calib.max_us)
        if self.watchdog_ms and self._pinger is None:
            self._command("WATCHDOG", self.watchdog_ms)
            self._pinger = threading.Thread(target=self._ping_loop, name=f"topo-ping {self.port}",
                                            daemon=True)
            self._pinger.start()

    def _move(self, pulses: dict[int, int]) -> None:
        for args in protocol.move_args(pulses):
            self._command("MOVE", *args)

    def _stop(self) -> None:
        if self._healthy:
            try:
                self._command("STOP")
                return
            except HardwareError:
                self.emergency_stop()
                raise
        self.emergency_stop()

    def _close(self) -> None:
        self._quit.set()
        if self._pinger is not None and self._pinger is not threading.current_thread():
            self._pinger.join(timeout=2 * self.timeout * (1 + RESENDS))
        self._pinger = None
        with self._lock:
            link, self._link = self._link, None
            self._healthy = False
            if link is not None:
                link.close()

    # -- public extras ---------------------------------------------------
    def emergency_stop(self) -> bool:
        """Send the emergency-stop byte ``!``; return whether the board confirmed (``$0,ESTOP``).

        Waits at most ``timeout`` for the confirmation; the board detaches every
        channel, so they must be attached again before moving.
        """
        with self._lock:
            if self._link is None:
                raise HardwareError(f"{self.port}: not open")
            self._link.write(protocol.ESTOP)
            self._last_sent = time.monotonic()
            self._attached.clear()
            deadline = time.monotonic() + self.timeout
            while (line := self._link.read_line(deadline, protocol.MAX_LINE)) is not None:
                try:
                    frame = protocol.parse(line)
                except FrameError:
                    continue
                if frame.seq == 0 and frame.word == "ESTOP":
                    return True
            return False

    def keepalive(self) -> None:
        """Send ``PING`` if the host has been silent for half the watchdog."""
        with self._lock:
            if self._healthy and self.watchdog_ms and \
                    time.monotonic() - self._last_sent >= self.watchdog_ms / 2000:
                self._command("PING")

    # -- protocol --------------------------------------------------------
    def _handshake(self) -> tuple[str, int, int]:
        link = self._open_link
        start = time.monotonic()
        deadline = start + self.connect_timeout
        self._seq = protocol.next_seq(self._seq)
        hello = protocol.encode(self._seq, "HELLO")
        next_hello = start
        while True:
            now = time.monotonic()
            if now >= deadline:
                raise HardwareError(
                    f"{self.port}: no topo-servo board answered within {self.connect_timeout:g} s "
                    "(is the topo_servo sketch flashed, at 115200 baud? StandardFirmata needs "
                    "the firmata backend)")
            if now >= next_hello:
                link.write(hello)
                self._last_sent = now
                next_hello = now + HELLO_INTERVAL_S
            line = link.read_line(min(next_hello, deadline), protocol.MAX_LINE)
            if line is None:
                continue
            try:
                frame = protocol.parse(line)
            except FrameError:
                continue
            if frame.seq == 0 and frame.word == "READY":
                next_hello = time.monotonic()       # booted: say hello now
            elif frame.seq == self._seq and frame.word == "OK":
                return self._check_hello(frame)
            elif frame.word == "ERR" and frame.seq in (0, self._seq):
                next_hello = time.monotonic()

    def _check_hello(self, frame: Frame) -> tuple[str, int, int]:
        args = frame.args
        if len(args) != 3 or not args[1].isdigit() or not args[2].isdigit():
            raise HardwareError(f"{self.port}: unexpected HELLO reply {','.join(args)!r}")
        name, version, channels = args[0], int(args[1]), int(args[2])
        if name != protocol.NAME or version != protocol.VERSION:
            raise HardwareError(f"{self.port}: the board speaks {name} {version}, "
                                f"this host {protocol.NAME} {protocol.VERSION}: flash the sketch of this version")
        return name, version, channels

    def _command(self, word: str, *args: object) -> Frame:
        """Send one frame and return the board's ``OK`` reply (resending as the protocol says)."""
        with self._lock:
            if not self._healthy or self._link is None:
                raise HardwareError(f"{self.port}: the link is down ({self._down or 'not open'}); "
                                    "close and open the backend again")
            self._seq = protocol.next_seq(self._seq)
            frame = protocol.encode(self._seq, word, *args)
            try:
                for _ in range(1 + RESENDS):
                    self._link.write(frame)
                    self._last_sent = time.monotonic()
                    reply = self._await_reply(self._seq, word)
                    if isinstance(reply, Frame):
                        return reply
                raise HardwareError(f"{self.port}: no valid reply to {word} after {1 + RESENDS} tries "
                                    f"of {self.timeout:g} s: the board stopped answering")
            except _BoardSaid:
                raise
            except HardwareError as exc:
                self._healthy, self._down = False, str(exc)
                raise
            except BaseException:
                # Interrupted with a frame in flight: the link state is unknown.
                self._healthy, self._down = False, "interrupted with a frame in flight"
                raise

    def _await_reply(self, seq: int, word: str) -> Frame | object | None:
        """The board's ``OK`` frame, :data:`_RESEND` when it asks for the frame again, None on silence."""
        deadline = time.monotonic() + self.timeout
        while (line := self._open_link.read_line(deadline, protocol.MAX_LINE)) is not None:
            try:
                reply = protocol.parse(line)
            except FrameError:
                continue                            # a garbled reply counts as none
            code = reply.args[0] if reply.args else ""
            if reply.seq == seq and reply.word == "OK":
                return reply
            if reply.word == "ERR" and reply.seq in (seq, 0) and code in _RESENDABLE:
                return _RESEND
            if reply.seq == seq and reply.word == "ERR":
                text = f" ({','.join(reply.args[1:])})" if len(reply.args) > 1 else ""
                raise _BoardSaid(f"{self.port}: the board refused {word}: {code or '?'}{text}")
            if reply.seq == 0 and reply.word in _UNSOLICITED:
                raise _BoardSaid(f"{self.port}: {_UNSOLICITED[reply.word]}")
            # Anything else is a late reply to an earlier frame: skip it.
        return None

    def _ping_loop(self) -> None:
        period = self.watchdog_ms / 4000
        while not self._quit.wait(period):
            try:
                self.keepalive()
            except HardwareError as exc:
                self._last_error = str(exc)
                return
