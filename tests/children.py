"""Child processes that tests interrupt: Ctrl-C works, and none is left behind.

A suite started as a background job inherits SIGINT *ignored*, and so would
every child it starts: Python then installs no KeyboardInterrupt handler and
a ``send_signal(SIGINT)`` does nothing. :func:`interruptible` (a
``preexec_fn``) gives the child the default handling back; :func:`interrupt`
sends Ctrl-C and kills the child if it does not end in time.
"""

from __future__ import annotations

import signal
import subprocess


def interruptible() -> None:
    """``preexec_fn`` for children a test will stop with SIGINT."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def interrupt(process: subprocess.Popen, timeout: float = 30.0) -> tuple[str, str]:
    """Ctrl-C ``process`` and return its remaining output; killed (and the error raised) if it hangs."""
    process.send_signal(signal.SIGINT)
    try:
        return process.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        process.kill()
        process.communicate()
        raise
