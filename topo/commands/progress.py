"""Progress of long work on stderr: a bar on a terminal, a line now and then elsewhere.

Sweeps, simulations and long drives report how far they are, so that a run
of minutes is never silent. On a terminal it is a tqdm bar, cleared at the
end; off a terminal (a log file, a CI job, a pipe) it is one plain line
every :data:`LINE_INTERVAL_S` seconds with the count, the percentage and an
estimate of the time left, so logs stay short. Standard output is never
touched: it carries the result.

Examples
--------
>>> import io
>>> log = io.StringIO()
>>> progress = Progress(1000, "workspace", "pose", stream=log, announce=True)
>>> progress.update(250); progress.close()
>>> log.getvalue().splitlines()[0]
'workspace: 0 of 1000 poses (0 %)'
"""

from __future__ import annotations

import sys
import time
from typing import TextIO

__all__ = ["Progress", "LINE_INTERVAL_S"]

#: Seconds between two progress lines off a terminal.
LINE_INTERVAL_S = 10.0


def _duration(seconds: float) -> str:
    if seconds < 60:
        return f"{seconds:.0f} s"
    if seconds < 3600:
        return f"{seconds / 60:.0f} min"
    if seconds < 86400 * 2:
        return f"{seconds / 3600:.1f} h"
    return f"{seconds / 86400:.0f} days"


class Progress:
    """Count ``total`` units of work done, shown on ``stream`` (default stderr).

    Parameters
    ----------
    total : int
    desc, unit : str
        What is done (``"workspace"``) and of what (``"pose"``).
    stream : text file, optional
    announce : bool
        Off a terminal, print a first line at once (else only after
        :data:`LINE_INTERVAL_S` seconds: short work prints nothing).
    interval : float
        Seconds between lines off a terminal.
    """

    def __init__(self, total: int, desc: str, unit: str, *, stream: TextIO | None = None,
                 announce: bool = False, interval: float = LINE_INTERVAL_S):
        self.total = int(total)
        self.desc, self.unit = desc, unit
        self.stream = stream if stream is not None else sys.stderr
        self.done = 0
        self.interval = interval
        self._start = time.monotonic()
        self._next = self._start + interval
        self._bar = None
        isatty = getattr(self.stream, "isatty", None)
        if isatty is not None and isatty():
            from tqdm import tqdm

            self._bar = tqdm(total=self.total, unit=unit, unit_scale=True, file=self.stream, leave=False, desc=desc)
        elif announce:
            self._line()

    def update(self, count: int = 1) -> None:
        """``count`` more units done."""
        self.done += count
        if self._bar is not None:
            self._bar.update(count)
            return
        now = time.monotonic()
        if now >= self._next:
            self._next = now + self.interval
            self._line(now)

    def _line(self, now: float | None = None) -> None:
        percent = 100.0 * self.done / self.total if self.total else 100.0
        text = f"{self.desc}: {self.done} of {self.total} {self.unit}s ({percent:.0f} %)"
        if now is not None and self.done:
            left = (now - self._start) / self.done * (self.total - self.done)
            text += f", about {_duration(left)} left"
        print(text, file=self.stream, flush=True)

    def close(self) -> None:
        """End the bar (a terminal's is cleared)."""
        if self._bar is not None:
            self._bar.close()
            self._bar = None
