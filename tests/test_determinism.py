"""Determinism (spec section 5): ``analyze --json`` is byte-identical under every hash seed.

Loop ids and contents, SOC order, solver labels and messages must not depend
on set or dict order of strings, which ``PYTHONHASHSEED`` changes between
runs. Each seed runs in its own interpreter (the seed is fixed at start-up).
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
from corpus import case

DATA = Path(__file__).parent / "data"

SCRIPT = """
import sys
from topo.cli import main
for f in sys.argv[1:]:
    print("==", f, main(["analyze", "--json", f]))
"""


def _run(seeds: tuple[int, ...], files: list[str]) -> list[str]:
    """The output of the analyses under each hash seed, the interpreters running side by side."""
    started = [subprocess.Popen([sys.executable, "-c", SCRIPT, *files], stdout=subprocess.PIPE,
                                stderr=subprocess.PIPE, text=True, env=dict(os.environ, PYTHONHASHSEED=str(seed)))
               for seed in seeds]
    outputs = []
    try:
        for process in started:
            out, err = process.communicate(timeout=600)
            assert process.returncode == 0, err
            outputs.append(out)
    finally:
        for process in started:  # none is left behind when one fails
            if process.poll() is None:
                process.kill()
                process.wait()
    return outputs


@pytest.mark.slow
def test_analyze_json_is_identical_under_every_hash_seed(tmp_path):
    files = ["klann-leg", "jansen-leg", "lizard", "watt-six-bar", "stephenson-six-bar", "3-rrr"]
    files += sorted(str(p) for p in DATA.glob("*.yaml"))
    for seed in (3, 17, 24):  # generated mechanisms with pins of three links and several loops
        c = case(seed)
        path = tmp_path / f"{c.doc['name']}.yaml"
        path.write_text(c.text)
        files.append(str(path))
    outputs = _run((0, 1, 2), files)
    statuses = [line.rsplit(" ", 1)[1] for line in outputs[0].splitlines() if line.startswith("== ")]
    assert statuses == ["0"] * len(files)  # every analysis ran and succeeded
    for other in outputs[1:]:
        assert other == outputs[0]
