"""Interrupting children works even when the suite itself ignores SIGINT (a background job)."""

from __future__ import annotations

import signal
import sys

import pytest
from children import child

SLEEPER = [sys.executable, "-c", "import time; print('up', flush=True); time.sleep(60)"]


@pytest.fixture
def sigint_ignored():
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    yield
    signal.signal(signal.SIGINT, previous)


def test_a_child_stops_on_ctrl_c_though_the_suite_ignores_it(sigint_ignored):
    with child(SLEEPER) as process:
        assert process.stdout.readline() == "up\n"
        process.send_signal(signal.SIGINT)
        _, err = process.communicate(timeout=10)
    assert process.returncode != 0 and "KeyboardInterrupt" in err


def test_a_child_left_running_by_a_failing_test_is_killed(sigint_ignored):
    with pytest.raises(AssertionError), child(SLEEPER) as process:
        assert process.stdout.readline() == "up\n"
        raise AssertionError("the test failed")
    assert process.wait(timeout=10) == -signal.SIGKILL  # killed on the way out, not left behind
