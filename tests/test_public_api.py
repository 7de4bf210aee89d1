"""The public API: what ``import topo`` offers, pinned, and the README's examples use it."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

import topo

ROOT = Path(__file__).resolve().parents[1]

PUBLIC = {
    "__version__", "load", "load_file", "load_text", "find_loops", "Loop", "grubler",
    "Analysis", "analyze", "assembly_plan", "solve_pose", "AssemblyPlan", "Solution",
    "Mechanism", "Link", "Joint", "JointKind", "Point", "Actuator", "ServoCalibration", "Gait", "Frame",
    "TopoError", "MechanismFileError", "UsageError", "UnknownNameError", "UnreachableError", "HardwareError",
    "CheckFailedError",
}


def test_all_is_pinned_and_every_name_exists():
    assert set(topo.__all__) == PUBLIC and len(topo.__all__) == len(PUBLIC)
    for name in topo.__all__:
        assert getattr(topo, name) is not None
    errors = [getattr(topo, n) for n in PUBLIC if n.endswith("Error")]
    assert all(issubclass(e, topo.TopoError) for e in errors)


def test_the_readme_python_examples_run_through_the_public_api():
    text = (ROOT / "README.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, re.S)
    assert blocks
    ran = 0
    for block in blocks:
        for module, names in re.findall(r"^from (topo\.[\w.]+) import ([\w, ]+)$", block, re.M):
            public = set(names.replace(" ", "").split(",")) & PUBLIC
            assert not public, f"README imports {public} from {module}: use topo.{public.pop()}"
        if "open_backend" in block:  # needs a board
            continue
        namespace: dict = {}
        exec(compile(block, "README.md", "exec"), namespace)  # the README's own examples
        plan = namespace.get("plan")
        if plan is not None:
            assert isinstance(plan, topo.AssemblyPlan) and plan.actuators
            ran += 1
    assert ran >= 2


def test_the_quick_path_through_the_api():
    m = topo.load("five-bar")
    analysis = topo.Analysis.of(m)
    sol = topo.solve_pose(m, {"A": 100.0, "E": 60.0})
    assert isinstance(sol, topo.Solution) and sol.reachable.tolist() == [True]
    assert analysis.plan() is topo.assembly_plan(m)
    assert np.allclose(sol.joints["A"][0], m.position("A"))
