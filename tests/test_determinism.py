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


def _run(seed: int, files: list[str]) -> str:
    env = dict(os.environ, PYTHONHASHSEED=str(seed))
    done = subprocess.run([sys.executable, "-c", SCRIPT, *files], capture_output=True, text=True, env=env,
                          timeout=600)
    assert done.returncode == 0, done.stderr
    return done.stdout


@pytest.mark.slow
def test_analyze_json_is_identical_under_every_hash_seed(tmp_path):
    files = ["klann-leg", "jansen-leg", "lizard", "watt-six-bar", "stephenson-six-bar", "3-rrr"]
    files += sorted(str(p) for p in DATA.glob("*.yaml"))
    for seed in (3, 17, 24):  # generated mechanisms with pins of three links and several loops
        c = case(seed)
        path = tmp_path / f"{c.doc['name']}.yaml"
        path.write_text(c.text)
        files.append(str(path))
    outputs = [_run(seed, files) for seed in (0, 1, 2)]
    statuses = [line.rsplit(" ", 1)[1] for line in outputs[0].splitlines() if line.startswith("== ")]
    assert statuses == ["0"] * len(files)  # every analysis ran and succeeded
    for other in outputs[1:]:
        assert other == outputs[0]
