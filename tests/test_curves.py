"""Point paths as data: topo workspace --curves and topo solve --gait --trace.

The CSV rows are read back and checked against independent solves of the
same inputs, against the workspace's own JSON (reachable count, bounds),
and against invariants (a crank pin stays on its circle, a gait trace is
cyclic and passes through its key frames).
"""

from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest
from conftest import loaded

from tests.conftest import BUNDLED
from topo.analysis import assembly_plan
from topo.interchange.curves import MAX_ROWS, curve_columns
from topo.loader import load


def _read(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    return rows


def test_four_bar_coupler_curve_rows_are_the_solved_positions(run_cli, tmp_path):
    out = tmp_path / "fb.csv"
    status, text, err = run_cli("workspace", "four-bar", "--grid", "36", "--curves", out)
    assert status == 0, err
    assert f"curves: {out} (36 rows, --grid 36)" in text
    rows = _read(out)
    assert list(rows[0]) == ["sample", "A", "x_B", "y_B", "x_C", "y_C", "reachable"]
    assert [int(r["sample"]) for r in rows] == list(range(36))
    values = np.linspace(-180.0, 180.0, 36)  # the declared range [-180, 180], ends included
    np.testing.assert_allclose([float(r["A"]) for r in rows], values, atol=1e-9)
    plan = assembly_plan(load("four-bar"))
    for r in rows:
        assert r["reachable"] == "1"  # a crank-rocker: the crank turns fully
        sol = plan.solve({"A": float(r["A"])})
        assert (float(r["x_C"]), float(r["y_C"])) == pytest.approx(tuple(sol.joints["C"][0]), abs=1e-9)
        assert math.hypot(float(r["x_B"]), float(r["y_B"])) == pytest.approx(1.5, abs=1e-9)  # crank length


def test_five_bar_grid_order_reachability_and_bounds_match_the_sweep(run_cli, tmp_path):
    out = tmp_path / "five.csv"
    status, report, err = run_cli("workspace", "five-bar", "--grid", "20", "--curves", out, "--json")
    assert status == 0, err
    report = json.loads(report)
    rows = _read(out)
    assert len(rows) == report["samples"] == 400
    lin_a, lin_e = np.linspace(45, 160, 20), np.linspace(0, 135, 20)
    for i in (0, 1, 19, 20, 399):  # the first actuator varies slowest
        assert float(rows[i]["A"]) == pytest.approx(lin_a[i // 20])
        assert float(rows[i]["E"]) == pytest.approx(lin_e[i % 20])
    reachable = [r for r in rows if r["reachable"] == "1"]
    assert len(reachable) == report["reachable"]
    assert 0 < len(reachable) < 400
    assert all(r["x_tip"] == "" and r["y_C"] == "" for r in rows if r["reachable"] == "0")
    for name in ("tip", "C", "B"):
        xs = [float(r[f"x_{name}"]) for r in reachable]
        ys = [float(r[f"y_{name}"]) for r in reachable]
        assert [min(xs), min(ys), max(xs), max(ys)] == pytest.approx(report["bounds"][name], abs=1e-9)
    assert "x_A" not in rows[0]  # a ground pin does not move


def test_curves_default_grid_keeps_within_the_row_limit_and_refuses_more(run_cli, tmp_path):
    out = tmp_path / "l.csv"
    status, _, err = run_cli("workspace", "lizard", "--grid", "18", "--curves", out)
    assert status == 2 and "more than 100,000" in err and "--grid 17 or less" in err
    assert not out.exists()
    status, text, err = run_cli("workspace", "five-bar", "--curves", out)  # 2 actuators: 60 x 60
    assert status == 0 and "3,600 rows, --grid 60" in text
    assert 17 ** 4 <= MAX_ROWS < 18 ** 4


def test_gait_trace_is_a_cyclic_path_through_the_key_frames(lizard, run_cli, tmp_path):
    out = tmp_path / "walk.csv"
    status, text, err = run_cli("solve", "lizard", "--gait", "walk", "--trace", out, "--trace-rate", "20")
    assert status == 0, err
    gait = lizard.gait("walk")
    rows = _read(out)
    t = [float(r["t"]) for r in rows]
    assert t[0] == 0 and t[-1] == pytest.approx(gait.period) and len(rows) == round(20 * gait.period) + 1
    assert all(r["reachable"] == "1" for r in rows)
    for k, frame in enumerate(gait.frames):
        row = rows[t.index(pytest.approx(k * gait.period / len(gait.frames)))]
        assert {a: float(row[a]) for a in frame} == pytest.approx(dict(frame))
    columns = [c for c in rows[0] if c.startswith(("x_", "y_"))]
    assert [float(rows[0][c]) for c in columns] == pytest.approx([float(rows[-1][c]) for c in columns], abs=1e-9)
    plan = assembly_plan(lizard)
    row = rows[7]
    sol = plan.solve({a: float(row[a]) for a in plan.actuators})
    assert (float(row["x_foot_fl"]), float(row["y_foot_fl"])) == pytest.approx(tuple(sol.points["foot_fl"][0]),
                                                                              abs=1e-9)
    assert (float(row["x_R8"]), float(row["y_R8"])) == pytest.approx(tuple(sol.joints["R8"][0]), abs=1e-9)


def test_a_gait_that_cannot_be_assembled_writes_nothing(run_cli, tmp_path):
    with open(load("five-bar").source) as f:
        source = f.read() + "\ngaits:\n  bad:\n    period: 1\n    frames:\n      - {A: 110, E: 70}\n" \
                                "      - {A: 160, E: 0}\n"
    path = tmp_path / "five.yaml"
    path.write_text(source)
    out = tmp_path / "t.csv"
    status, stdout, err = run_cli("solve", path, "--gait", "bad", "--trace", out)
    assert (status, stdout) == (3, "") and "gait 'bad' cannot be assembled at t = " in err and "loop L1" in err
    assert not out.exists()


@pytest.mark.parametrize("argv, message", [
    (["--gait", "walk"], "go together"),
    (["--trace", "x.csv"], "go together"),
    (["--gait", "run", "--trace", "x.csv"], "no gait 'run'"),
    (["--gait", "walk", "--trace", "x.csv", "--set", "R1=90"], "--set does not apply along a gait"),
    (["--gait", "walk", "--trace", "x.csv", "--trace-rate", "0"], "rate must be a positive"),
])
def test_bad_trace_arguments_exit_2(argv, message, run_cli, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    status, stdout, err = run_cli("solve", "lizard", *argv)
    assert (status, stdout) == (2, "") and message in err
    assert not (tmp_path / "x.csv").exists()


@pytest.mark.slow
@pytest.mark.parametrize("name", BUNDLED)
def test_every_bundled_mechanism_writes_its_curves(name, run_cli, tmp_path):
    out = tmp_path / "c.csv"
    status, report, err = run_cli("workspace", name, "--grid", "3", "--curves", out, "--json")
    assert status == 0, err
    report = json.loads(report)
    plan = assembly_plan(loaded(name))
    rows = _read(out)
    assert len(rows) == 3 ** len(plan.actuators) == report["samples"]
    names = curve_columns(plan)
    assert list(rows[0]) == ["sample", *plan.actuators, *[f"{a}_{n}" for n in names for a in "xy"], "reachable"]
    assert sum(r["reachable"] == "1" for r in rows) == report["reachable"]
    assert {p.name for p in loaded(name).points} <= set(names)
