"""Interrupting children works even when the suite itself ignores SIGINT (a background job)."""

from __future__ import annotations

import signal
import subprocess
import sys

import pytest
from children import interrupt, interruptible

SLEEPER = [sys.executable, "-c", "import time; print('up', flush=True); time.sleep(60)"]


@pytest.fixture
def sigint_ignored():
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    yield
    signal.signal(signal.SIGINT, previous)


def test_an_interruptible_child_stops_on_ctrl_c_though_the_suite_ignores_it(sigint_ignored):
    child = subprocess.Popen(SLEEPER, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                             preexec_fn=interruptible)
    assert child.stdout.readline() == "up\n"
    _, err = interrupt(child, timeout=10)
    assert child.returncode != 0 and "KeyboardInterrupt" in err


def test_without_it_the_child_would_ignore_ctrl_c_and_is_killed_not_left(sigint_ignored):
    child = subprocess.Popen(SLEEPER, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert child.stdout.readline() == "up\n"
    with pytest.raises(subprocess.TimeoutExpired):
        interrupt(child, timeout=1)
    assert child.poll() == -signal.SIGKILL  # killed, not left running
