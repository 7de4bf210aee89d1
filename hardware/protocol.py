"""The ``topo-servo`` serial protocol, version 1, as pure functions.

The host and the Arduino sketch in ``hardware/firmware/`` exchange ASCII lines
(115200 baud, 8N1, at most 120 bytes with the ``\\n``)::

    $<seq>,<WORD>[,<arg>]...*<XX>\\n

``seq`` is 1..65535 for host commands (incremented per command, wrapping to 1)
and 0 for frames the device sends unasked (``READY``, ``WATCHDOG``,
``ESTOP``); ``XX`` is the XOR of every byte between ``$`` and ``*`` in two
upper-case hex digits, as in NMEA 0183. The device answers every host frame
with the same ``seq``: ``OK[,data...]`` or ``ERR,<CODE>[,text]``. A single
byte ``!`` anywhere is an emergency stop.

This module encodes and parses frames and splits pose commands; it does no
I/O (the ``arduino`` backend in :mod:`hardware.arduino` does), so everything
here is tested on byte strings.

Examples
--------
>>> encode(1, "HELLO")
b'$1,HELLO*5F\\n'
>>> parse(b"$1,OK,topo-servo,1,12*53\\r\\n")
Frame(seq=1, word='OK', args=('topo-servo', '1', '12'))
>>> parse(b"$1,OK*00\\n")
Traceback (most recent call last):
    ...
hardware.protocol.FrameError: CHECKSUM: checksum 00 does not match 19
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass

__all__ = [
    "NAME",
    "VERSION",
    "BAUDRATE",
    "MAX_LINE",
    "MAX_SEQ",
    "ESTOP",
    "ERROR_CODES",
    "Frame",
    "FrameError",
    "checksum",
    "encode",
    "parse",
    "next_seq",
    "move_args",
]

NAME = "topo-servo"
VERSION = 1
BAUDRATE = 115200
#: Longest line in bytes, the ``\n`` included.
MAX_LINE = 120
MAX_SEQ = 65535
#: The emergency-stop byte: detaches every channel wherever it appears.
ESTOP = b"!"
ERROR_CODES = ("CHECKSUM", "SYNTAX", "UNKNOWN", "CHANNEL", "RANGE", "PIN")

# Text in a frame never holds the framing bytes, nor the emergency stop.
_FORBIDDEN = re.compile(r"[$*,!\r\n]")
_FRAME = re.compile(rb"\$([^*]*)\*([0-9A-Fa-f]{2})")


@dataclass(frozen=True, slots=True)
class Frame:
    """One parsed frame: sequence number, word and arguments (as text)."""

    seq: int
    word: str
    args: tuple[str, ...] = ()


class FrameError(ValueError):
    """A line that is not a valid frame.

    Attributes
    ----------
    code : str
        ``"CHECKSUM"`` or ``"SYNTAX"``: the error code a device answers with.
    seq : int
        The frame's sequence number when it could be read, else 0.
    """

    def __init__(self, code: str, message: str, seq: int = 0):
        super().__init__(f"{code}: {message}")
        self.code = code
        self.seq = seq


def checksum(body: bytes | str) -> str:
    """XOR of the bytes of ``body`` as two upper-case hex digits (NMEA 0183).

    >>> checksum("GPGLL,5300.97914,N,00259.98174,E,125926,A")   # an NMEA sentence
    '28'
    """
    data = body.encode("ascii") if isinstance(body, str) else body
    value = 0
    for byte in data:
        value ^= byte
    return f"{value:02X}"


def encode(seq: int, word: str, *args: object) -> bytes:
    """Encode one frame, ``\\n`` included.

    Raises
    ------
    ValueError
        If ``seq`` is outside 0..65535, a field holds ``$ * , !`` or a line
        break, or the line would exceed :data:`MAX_LINE` bytes.

    >>> encode(7, "ATTACH", 0, 3, 544, 2400)
    b'$7,ATTACH,0,3,544,2400*20\\n'
    """
    if not 0 <= seq <= MAX_SEQ:
        raise ValueError(f"seq {seq} is outside 0..{MAX_SEQ}")
    fields = [str(seq), word, *(str(a) for a in args)]
    for text in fields[1:]:
        if not text or _FORBIDDEN.search(text):
            raise ValueError(f"frame field {text!r} is empty or holds a reserved character")
    body = ",".join(fields)
    line = f"${body}*{checksum(body)}\n".encode("ascii")
    if len(line) > MAX_LINE:
        raise ValueError(f"frame of {len(line)} bytes exceeds {MAX_LINE}: {line[:40]!r}...")
    return line


def parse(line: bytes) -> Frame:
    """Parse one line (with or without its ``\\r\\n``) into a :class:`Frame`.

    Raises
    ------
    FrameError
        ``CHECKSUM`` when the checksum does not match (carrying the seq when
        it is readable), ``SYNTAX`` for anything else that is not a frame.

    >>> parse(b"$0,READY,topo-servo,1,4*2A")
    Frame(seq=0, word='READY', args=('topo-servo', '1', '4'))
    >>> parse(b"hello")
    Traceback (most recent call last):
        ...
    hardware.protocol.FrameError: SYNTAX: not a frame: b'hello'
    """
    text = line.rstrip(b"\n").rstrip(b"\r")
    if len(text) + 1 > MAX_LINE:
        raise FrameError("SYNTAX", f"line of {len(text) + 1} bytes exceeds {MAX_LINE}")
    match = _FRAME.fullmatch(text)
    if match is None:
        raise FrameError("SYNTAX", f"not a frame: {text[:40]!r}")
    body, given = match.group(1), match.group(2).decode("ascii").upper()
    fields = body.split(b",")
    seq = int(fields[0]) if fields[0].isdigit() and len(fields[0]) <= 5 else None
    expected = checksum(body)
    if given != expected:
        raise FrameError("CHECKSUM", f"checksum {given} does not match {expected}",
                         seq if seq is not None and seq <= MAX_SEQ else 0)
    if seq is None or seq > MAX_SEQ:
        raise FrameError("SYNTAX", f"unreadable seq {fields[0][:8]!r}")
    try:
        words = [f.decode("ascii") for f in fields[1:]]
    except UnicodeDecodeError:
        raise FrameError("SYNTAX", "non-ASCII bytes in frame", seq) from None
    if not words or not words[0] or "!" in body.decode("ascii"):
        raise FrameError("SYNTAX", "frame without a word", seq)
    return Frame(seq, words[0], tuple(words[1:]))


def next_seq(seq: int) -> int:
    """The sequence number after ``seq`` (1..65535, wrapping to 1; never 0).

    >>> next_seq(1), next_seq(65535)
    (2, 1)
    """
    return 1 if seq >= MAX_SEQ else seq + 1


def move_args(pulses: Mapping[int, int]) -> list[tuple[str, ...]]:
    """Split a pose into the argument lists of as few ``MOVE`` frames as fit.

    Every list fits a line whatever its seq (five digits are reserved), so a
    pose with many channels becomes several frames, as the protocol asks.
    Channels go in increasing order.

    >>> move_args({1: 1500, 0: 1200})
    [('0:1200', '1:1500')]
    >>> [len(a) for a in move_args({ch: 2400 for ch in range(32)})]
    [14, 13, 5]
    """
    items = [f"{int(ch)}:{int(us)}" for ch, us in sorted(pulses.items())]
    overhead = len(f"${MAX_SEQ},MOVE*XX\n")
    chunks: list[tuple[str, ...]] = []
    current: list[str] = []
    size = overhead
    for item in items:
        if current and size + 1 + len(item) > MAX_LINE:
            chunks.append(tuple(current))
            current, size = [], overhead
        current.append(item)
        size += 1 + len(item)
    if current:
        chunks.append(tuple(current))
    return chunks

