"""Poses per second along a path (``solve(..., path=True)``) against batch mode.

A path is solved in order, so that every loop stays on the branch of its
previous pose (spec section 5); a batch solves independent samples from the
reference pose. The path solver takes the batch solutions wherever they are
continuous with their neighbours and continues sample by sample only where
they are not (near singularities, where branches meet). This script prints,
for a 3-RRR platform (Newton) and the lizard and a five-bar leg (closed-form
dyads), the poses per second (CPU time) of ``S`` poses in batch, along the
path, and, for Newton loops, along the path sample by sample everywhere (the
tests' oracle ``tests/oracles/newton_path.py``, ``follow_each``: the path
mode before the batch was reused), how far the path results are from the
sample-by-sample ones, the share of poses reached and the mode changes.

Usage: ``python benchmarks/bench_path.py [--samples S] [--runs R]``
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np

#: The tests' directory, which holds the sample-by-sample oracle.
TESTS = Path(__file__).resolve().parents[1] / "tests"


def _route(plan, samples: int) -> dict[str, np.ndarray]:
    """A smooth closed route through every actuator's range (Lissajous figure, 3 turns)."""
    t = np.linspace(0.0, 1.0, samples)
    out = {}
    for k, drive in enumerate(plan.drives):
        lo, hi = drive.range if drive.range is not None else (drive.reference - 20, drive.reference + 20)
        mid, amp = 0.5 * (lo + hi), 0.4 * (hi - lo)
        out[drive.name] = mid + amp * np.sin(2 * np.pi * (k + 1) * 3 * t + k)
    return out


def _cpu(plan, inputs, path: bool, runs: int):
    best, result = float("inf"), None
    for _ in range(runs):
        start = time.process_time()
        result = plan.solve(inputs, path=path)
        best = min(best, time.process_time() - start)
    return best, result


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=10_000)
    parser.add_argument("--runs", type=int, default=3)
    args = parser.parse_args(argv)

    sys.path.insert(0, str(TESTS))
    from oracles.newton_path import follow_each

    from solvers.newton import path as newton_path
    from topo.analysis import assembly_plan
    from topo.loader import load

    print(f"{os.cpu_count()} cores, {args.samples} poses per run, best of {args.runs} (CPU time)")
    print(f"{'mechanism':<14}{'batch':>12}{'path':>12}{'each':>12}{'path/batch':>12}{'max diff':>11}"
          f"{'reached':>9}  mode changes")
    for name in ("3-rrr", "lizard", "five-bar-leg"):
        plan = assembly_plan(load(name))
        inputs = _route(plan, args.samples)
        plan.solve({k: v[:10] for k, v in inputs.items()}, path=True)   # compile the equations first
        batch, _ = _cpu(plan, inputs, False, args.runs)
        along, fast = _cpu(plan, inputs, True, args.runs)
        if "newton" in plan.solvers.values():
            original = newton_path.follow
            newton_path.follow = follow_each      # the sample-by-sample reference
            try:
                each, slow = _cpu(plan, inputs, True, 1)
            finally:
                newton_path.follow = original
        else:   # closed forms have no sample-by-sample variant: the path is the batch plus the branch choice
            each, slow = float("nan"), fast
        both = fast.reachable & slow.reachable
        diff = max((float(np.abs(fast.joints[p][both] - slow.joints[p][both]).max()) for p in fast.joints),
                   default=0.0) if both.any() else 0.0
        rate = [args.samples / t for t in (batch, along, each)]
        each_text = f"{rate[2]:>10.0f}/s" if each == each else f"{'-':>12}"
        print(f"{name:<14}{rate[0]:>10.0f}/s{rate[1]:>10.0f}/s{each_text}{along / batch:>12.2f}"
              f"{diff:>11.1e}{fast.reachable.mean():>9.0%}  {len(fast.mode_changes)}")


if __name__ == "__main__":
    main()
