"""Device emulators on pseudo-terminals: a board without the board.

Each emulator owns a pseudo-terminal pair (:func:`os.openpty`), answers on
the master side in a thread, and offers the slave side as :attr:`PtyDevice.port`,
a path the host opens with pyserial exactly as it opens ``/dev/ttyACM0``. The
tests drive the real :class:`serial.Serial` code path against them, and a
user can try ``topo drive`` without a board::

    python -m hardware.emulators topo-servo     # prints a port path, then serves

The emulators are written from the documents, not from the host's code, so
they check the host rather than mirror it: :mod:`.topo_servo` from
serial-protocol.md, :mod:`.firmata` from the Firmata 2.x protocol and the
StandardFirmata sketch (with the AVR Servo library's behaviour).

Like a real UNO, an emulator can reset when the host opens the port (it sees
the open as the input flush pyserial does, through the terminal's packet
mode), boot for a moment while it ignores input, and then send its banner.

Examples
--------
>>> import serial
>>> from hardware.emulators.topo_servo import TopoServoEmulator
>>> with TopoServoEmulator() as board:           # an UNO: resets when the port opens
...     host = serial.serial_for_url(board.port, baudrate=115200, timeout=1)
...     banner = host.readline()
...     _ = host.write(b"$1,HELLO*5F\\n")
...     reply = host.readline()
...     host.close()
>>> banner, reply
(b'$0,READY,topo-servo,1,12*1D\\n', b'$1,OK,topo-servo,1,12*53\\n')
"""

from __future__ import annotations

import abc
import fcntl
import os
import select
import struct
import termios
import threading
import time
import tty

__all__ = ["PtyDevice"]

_TIOCPKT_FLUSHREAD = 0x01


class PtyDevice(abc.ABC):
    """Base of the emulators: a pty pair and a thread serving its master side.

    Subclasses implement :meth:`on_bytes` (bytes from the host), and may
    override :meth:`on_open` (the host opened the port) and :meth:`tick`
    (called about every 5 ms, for timers such as a watchdog).

    Attributes
    ----------
    port : str
        Path of the slave side, for the host.
    received : bytearray
        Every byte the host sent, in order (also while hung or booting).
    opens : int
        How many times the host opened the port.
    """

    def __init__(self) -> None:
        self._master, self._slave = os.openpty()
        tty.setraw(self._slave)           # no echo, no line editing, before any host opens it
        # Packet mode reports the input flush pyserial does on open: our "DTR reset".
        fcntl.ioctl(self._master, termios.TIOCPKT, struct.pack("i", 1))
        self.port = os.ttyname(self._slave)
        self.received = bytearray()
        self.opens = 0
        self.lock = threading.RLock()
        self._quit = threading.Event()
        self._unplug = threading.Event()
        self._thread: threading.Thread | None = None

    # -- to override -----------------------------------------------------
    def on_open(self) -> None:  # noqa: B027 - an optional hook, not abstract
        """The host opened the port (default: nothing)."""

    @abc.abstractmethod
    def on_bytes(self, data: bytes) -> None:
        """Bytes arrived from the host."""

    def tick(self, now: float) -> None:  # noqa: B027 - an optional hook, not abstract
        """Called about every 5 ms with ``time.monotonic()``."""

    # -- for subclasses --------------------------------------------------
    def send(self, data: bytes) -> None:
        """Write bytes toward the host (dropped once unplugged)."""
        if self._master >= 0 and not self._unplug.is_set():
            os.write(self._master, data)

    # -- lifecycle -------------------------------------------------------
    def start(self) -> PtyDevice:
        self._thread = threading.Thread(target=self._serve, name=f"{type(self).__name__} {self.port}",
                                        daemon=True)
        self._thread.start()
        return self

    def unplug(self) -> None:
        """Pull the cable: close the master side, so the host's reads and writes fail."""
        self._unplug.set()

    def close(self) -> None:
        """Stop serving and release the pty."""
        self._quit.set()
        if self._thread is not None:
            self._thread.join(timeout=5)
            self._thread = None
        for name in ("_master", "_slave"):
            fd = getattr(self, name)
            if fd >= 0:
                os.close(fd)
                setattr(self, name, -1)

    def __enter__(self) -> PtyDevice:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _serve(self) -> None:
        while not self._quit.is_set():
            if self._unplug.is_set():
                with self.lock:
                    os.close(self._master)
                    self._master = -1
                return
            ready, _, _ = select.select([self._master], [], [], 0.005)
            with self.lock:
                if ready:
                    try:
                        packet = os.read(self._master, 4096)
                    except OSError:
                        return
                    if packet[:1] == b"\x00":
                        self.received += packet[1:]
                        self.on_bytes(packet[1:])
                    elif packet and packet[0] & _TIOCPKT_FLUSHREAD:
                        self.opens += 1
                        self.on_open()
                self.tick(time.monotonic())
