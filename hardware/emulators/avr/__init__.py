"""The real firmware on a simulated UNO: simavr with the topo sketch's ELF.

``harness.c`` (built by ``python -m hardware.firmware build``) runs the ELF
in libsimavr at 16 MHz with its UART on a pseudo-terminal, paces simulated
time to real time, and writes a VCD trace: the pins D2..D19, every byte on
the serial line (``RX`` from the host, ``TX`` to it), the lowest stack
pointer (``SP``) and whether the line is connected (``LINK``). It prints the
terminal's path as its first line and runs until SIGTERM::

    python -m hardware.emulators avr [--vcd FILE] [--firmware ELF]

:class:`AvrBoard` starts the harness for the tests, and :func:`read_trace`
reads its trace (a :class:`Trace`: pulse widths measured on the pins, the
bytes each way, all in simulated time).

Examples
--------
>>> trace = parse_vcd('''$timescale 1 ps $end
... $var wire 1 D D3 $end
... $var wire 8 r RX $end
... $enddefinitions $end
... #0
... zD
... #1000000
... 1D
... b00100001 r
... #1500000000
... 0D
... ''')
>>> trace.pulses(3), trace.received()
([(1000000, 1499.0)], b'!')
"""

from __future__ import annotations

import os
import select
import signal
import subprocess
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

__all__ = ["AvrBoard", "Trace", "parse_vcd", "read_trace", "PS_PER_US"]

PS_PER_US = 1_000_000


@dataclass
class Trace:
    """A harness trace; every time is in picoseconds of simulated time.

    Attributes
    ----------
    edges : dict
        ``{pin: [(t, level), ...]}`` for every digital pin that changed.
    rx, tx : list
        ``[(t, byte), ...]``: bytes from the host at the connector (also after
        a cut), and bytes the firmware sent.
    sp : list
        ``[(t, sp), ...]`` each time the stack pointer reached a new low.
    link : list
        ``[(t, 0 or 1), ...]``: the serial line connected (1) or cut (0).
    end : int
        The last time stamp in the trace.
    """

    edges: dict[int, list[tuple[int, int]]] = field(default_factory=dict)
    rx: list[tuple[int, int]] = field(default_factory=list)
    tx: list[tuple[int, int]] = field(default_factory=list)
    sp: list[tuple[int, int]] = field(default_factory=list)
    link: list[tuple[int, int]] = field(default_factory=list)
    end: int = 0

    def pulses(self, pin: int) -> list[tuple[int, float]]:
        """Complete high pulses on ``pin`` as ``(rising edge, width in us)``."""
        found, rise = [], None
        for t, level in self.edges.get(pin, []):
            if level == 1:
                rise = t
            elif rise is not None:
                found.append((rise, (t - rise) / PS_PER_US))
                rise = None
        return found

    def high_at_end(self, pin: int) -> bool:
        """Whether ``pin`` was high when the trace ended."""
        changes = self.edges.get(pin, [])
        return bool(changes) and changes[-1][1] == 1

    def received(self) -> bytes:
        """Every byte the host sent."""
        return bytes(b for _, b in self.rx)

    def sent(self) -> bytes:
        """Every byte the firmware sent."""
        return bytes(b for _, b in self.tx)

    def lines(self, direction: str = "tx", *, start: bool = False) -> list[tuple[int, bytes]]:
        """Lines each way (``direction`` "rx" or "tx") as ``(time, line)``.

        The time is that of the line's ``\\n``, or of its first byte with ``start``.
        """
        found, current, first = [], bytearray(), 0
        for t, byte in getattr(self, direction):
            if not current:
                first = t
            current.append(byte)
            if byte == 0x0A:
                found.append((first if start else t, bytes(current)))
                current = bytearray()
        return found

    @property
    def sp_min(self) -> int | None:
        """The lowest stack pointer of the run."""
        return min((v for _, v in self.sp), default=None)


def parse_vcd(text: str) -> Trace:
    """Read the VCD the harness writes (a VCD subset: scalars and vectors)."""
    names: dict[str, str] = {}
    trace, now, header = Trace(), 0, True
    for line in text.splitlines():
        if header:
            fields = line.split()
            if fields[:1] == ["$var"] and len(fields) >= 5:
                names[fields[3]] = fields[4]
            elif fields[:1] == ["$enddefinitions"]:
                header = False
            continue
        if not line or line.startswith("$"):
            continue
        if line[0] == "#":
            now = int(line[1:])
            trace.end = now
            continue
        if line[0] == "b":
            bits, ident = line[1:].split()
            value, name = int(bits, 2), names.get(ident, "")
            target = {"RX": trace.rx, "TX": trace.tx, "SP": trace.sp}.get(name)
            if target is not None:
                target.append((now, value))
            continue
        level, name = line[0], names.get(line[1:], "")
        if name == "LINK":
            trace.link.append((now, int(level == "1")))
        elif name.startswith("D") and level in "01":
            trace.edges.setdefault(int(name[1:]), []).append((now, int(level)))
    return trace


def read_trace(path: Path) -> Trace:
    """Parse the VCD file at ``path`` (complete up to its last flush)."""
    return parse_vcd(Path(path).read_text(encoding="ascii", errors="replace"))


class AvrBoard:
    """The harness with the firmware, on a pseudo-terminal, for the tests.

    Parameters
    ----------
    firmware, harness : Path
        The ELF and the harness binary (``python -m hardware.firmware build``).
    vcd : Path, optional
        Where the trace goes (default: a temporary file removed by :meth:`close`).
    corrupt_requests, corrupt_replies : tuple of int
        1-based lines from the host to garble (the board sees a checksum
        error) and replies to garble (the host sees no valid reply).
    cut_after : int, optional
        Cut the serial line after that many replies (0: a board that never answers).
    """

    def __init__(self, firmware: Path, harness: Path, *, vcd: Path | None = None,
                 corrupt_requests: tuple[int, ...] = (), corrupt_replies: tuple[int, ...] = (),
                 cut_after: int | None = None):
        self.firmware, self.harness = Path(firmware), Path(harness)
        self._own_vcd = vcd is None
        if vcd is None:
            handle, name = tempfile.mkstemp(suffix=".vcd", prefix="topo-avr-")
            os.close(handle)
            vcd = Path(name)
        self.vcd = Path(vcd)
        self.command = [str(self.harness), "--firmware", str(self.firmware), "--vcd", str(self.vcd)]
        for n in corrupt_requests:
            self.command += ["--corrupt-rx", str(n)]
        for n in corrupt_replies:
            self.command += ["--corrupt-tx", str(n)]
        if cut_after is not None:
            self.command += ["--cut-after", str(cut_after)]
        self.port = ""
        self.returncode: int | None = None
        self._process: subprocess.Popen[bytes] | None = None
        self._stderr = tempfile.TemporaryFile()  # noqa: SIM115 - the harness writes it while it runs

    def start(self, timeout: float = 10.0) -> AvrBoard:
        """Start the harness and wait for its port (the firmware's banner)."""
        self._process = subprocess.Popen(self.command, stdout=subprocess.PIPE, stderr=self._stderr)
        stdout = self._process.stdout
        assert stdout is not None
        ready, _, _ = select.select([stdout], [], [], timeout)
        first = stdout.readline().decode().strip() if ready else ""
        if not first:
            self.close()
            raise RuntimeError(f"the simavr harness gave no port: {self.stderr()}")
        self.port = first
        return self

    @property
    def running(self) -> bool:
        return self._process is not None and self._process.poll() is None

    def unplug(self) -> None:
        """Pull the cable: end the harness, so its terminal goes away."""
        self.close()

    def close(self) -> int | None:
        """Stop the harness (SIGTERM) and return its exit status (0: clean)."""
        if self._process is not None:
            if self._process.poll() is None:
                self._process.send_signal(signal.SIGTERM)
                try:
                    self._process.wait(timeout=10)
                except subprocess.TimeoutExpired:
                    self._process.kill()
                    self._process.wait()
            self.returncode = self._process.returncode
            if self._process.stdout is not None:
                self._process.stdout.close()
            self._process = None
        return self.returncode

    def remove_trace(self) -> None:
        """Delete a temporary trace and the harness's messages (after :meth:`close`)."""
        if self._own_vcd and self.vcd.exists():
            self.vcd.unlink()
        self._stderr.close()

    def stderr(self) -> str:
        """What the harness and libsimavr reported on stderr."""
        if self._stderr.closed:
            return ""
        self._stderr.seek(0)
        return self._stderr.read().decode(errors="replace")

    def trace(self, settle: float = 0.03) -> Trace:
        """The trace so far (after ``settle`` seconds for the harness to flush it)."""
        if self.running:
            time.sleep(settle)
        return read_trace(self.vcd)

    def __enter__(self) -> AvrBoard:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.close()
        self.remove_trace()
