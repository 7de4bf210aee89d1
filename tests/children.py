"""Child processes for tests that send them signals.

A test suite started in the background (``pytest &``) runs with SIGINT
ignored, and its children inherit that: Python then never turns SIGINT into
KeyboardInterrupt. :func:`default_signals` (a ``preexec_fn``) gives the
child the default dispositions back. :func:`child` kills the process on the
way out whatever happens, so a failing test leaves nothing running.
"""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
from collections.abc import Iterator, Sequence

__all__ = ["default_signals", "child", "topo_command"]


def default_signals() -> None:
    """In the child before exec: SIGINT, SIGTERM and SIGHUP back to their defaults."""
    for signum in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
        signal.signal(signum, signal.SIG_DFL)


def topo_command(*args: str) -> list[str]:
    """``python -m topo ARGS`` with this interpreter."""
    return [sys.executable, "-m", "topo", *args]


@contextlib.contextmanager
def child(command: Sequence[str], **options) -> Iterator[subprocess.Popen]:
    """Start ``command`` (text pipes, unbuffered Python, default signals); kill it at the end if alive."""
    options.setdefault("stdout", subprocess.PIPE)
    options.setdefault("stderr", subprocess.PIPE)
    options.setdefault("text", True)
    options.setdefault("env", dict(os.environ, PYTHONUNBUFFERED="1"))
    process = subprocess.Popen(list(command), preexec_fn=default_signals, **options)
    try:
        yield process
    finally:
        if process.poll() is None:
            process.kill()
        with contextlib.suppress(subprocess.TimeoutExpired):
            process.communicate(timeout=10)
