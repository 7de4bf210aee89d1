"""The whole table of seed-math section 3.8, row by row.

Columns: n, m, Grübler, ξ per loop (twist spaces), F, drivers -> F*, output
POC at the assembled poses (instantaneous label and dimension), and the
constraint degrees Δ_j / coupling degree κ of the basic kinematic chains.
Rows not bundled with topo live in ``tests/data``.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from topo.analysis import Analysis
from topo.loader import load
from topo.loops import find_loops
from topo.structure.coupling import coupling_degree
from topo.structure.dof import grubler
from topo.structure.driving import check_driving_pairs
from topo.structure.mobility import analyze_mobility

DATA = Path(__file__).parent / "data"

# name: (source, n, m, grubler, xi, F, drivers, output label, output dim, deltas per chain, kappa)
TABLE = {
    "four-bar": ("four-bar", 4, 4, 1, [3], 1, ["A"], "t^1 r^1", 1, [[0]], 0),
    "five-bar": ("five-bar", 5, 5, 2, [3], 2, ["A", "E"], "t^2 r^1", 2, [[0]], 0),
    "parallelogram": (DATA / "parallelogram.yaml", 4, 4, 1, [3], 1, ["A"], "t^1 r^0", 1, [[0]], 0),
    "double parallelogram": (DATA / "double-parallelogram.yaml", 5, 6, 0, [3, 2], 1, ["A"],
                             "t^1 r^0", 1, [[0], [0]], 0),
    "slider-crank": (DATA / "slider-crank.yaml", 4, 4, 1, [3], 1, ["A"], "t^1 r^0", 1, [[0]], 0),
    "PPP wedge": (DATA / "ppp-wedge.yaml", 3, 3, 0, [2], 1, ["P1"], "t^1 r^0", 1, [[0]], 0),
    "planar 3-RRR": (DATA / "3rrr.yaml", 8, 9, 3, [3, 3], 3, ["R11", "R21", "R31"], "t^2 r^1", 3,
                     [[1, -1]], 1),
    "robotic lizard": ("lizard", 13, 16, 4, [3, 3, 3, 3], 4, ["R1", "R5", "R11", "R12"], None, None,
                       [[0], [0], [0], [0]], 0),
}


@pytest.fixture(scope="module", params=sorted(TABLE))
def row(request):
    source, *expected = TABLE[request.param]
    m = load(source)
    loops = find_loops(m)
    return request.param, m, loops, Analysis(m).mobility_report, expected


def test_counts_and_grubler(row):
    name, m, loops, report, (n, joints, g, *_) = row
    assert (len(m.links), len(m.joints), grubler(m)) == (n, joints, g)


def test_xi_per_loop_from_the_twist_spaces(row):
    name, m, loops, report, (_, _, _, xi, *_) = row
    assert [entry["xi_numeric"] for entry in report["loops"]] == xi


def test_true_mobility(row):
    name, m, loops, report, (_, _, _, _, f, *_) = row
    assert report["dof"]["numeric"] == f


def test_yang_rules_agree_except_where_metric_geometry_decides(row):
    name, m, loops, report, (_, _, g, xi, f, *_) = row
    symbolic = [entry["xi"] for entry in report["loops"]]
    if name == "double parallelogram":
        # generic rules see a rigid structure; the warning names the loop and the parallelogram
        assert symbolic == [3, 3] and report["dof"]["poc"] == 0
        assert any("loop L2" in w and "parallelogram" in w for w in report["warnings"])
    else:
        assert symbolic == xi and report["dof"]["poc"] == f
    if g != f:  # the Grübler failures are explained
        assert any(w.startswith("Grübler-Kutzbach gives F = 0") for w in report["warnings"])


def test_drivers_give_f_star_zero(row):
    name, m, loops, report, (_, _, _, _, f, drivers, *_) = row
    check = check_driving_pairs(m, drivers, analyze_mobility(m, loops))
    assert check.valid and check.f_star == 0 and check.f_star_poc == 0 and check.dof == f


def test_output_poc_at_the_assembled_poses(row):
    name, m, loops, report, (*_, label, dim, _, _) = row
    if label is None:
        assert "platform" not in report["poc"]  # no output declared
    else:
        assert report["poc"]["platform_numeric"] == {"set": label, "dim": dim}


def test_constraint_degrees_and_coupling(row):
    name, m, loops, report, (*_, drivers, _, _, deltas, kappa) = row
    result = coupling_degree(m, drivers, analyze_mobility(m))
    assert [list(c.deltas) for c in result.chains] == deltas
    assert result.kappa == kappa
    assert all(sum(c.deltas) == 0 for c in result.chains)  # a BKC has F = 0


def test_lizard_counter_example_drivers(lizard):
    # seed-math 2.4: {R1, R2, R3, R4} give ξ = [1,3,3,3] and F* = 2, invalid
    m = lizard
    check = check_driving_pairs(m, ["R1", "R2", "R3", "R4"], analyze_mobility(m))
    assert (check.valid, check.f_star, check.f_star_poc) == (False, 2, 2)


def test_slider_crank_output_is_a_slide_along_its_axis():
    report = Analysis(load(DATA / "slider-crank.yaml")).mobility_report
    assert report["poc"]["platform"] == "t^1(∥D) r^0"


def test_parallelogram_output_never_turns_and_the_report_says_so():
    m = load(DATA / "parallelogram.yaml")
    report = Analysis(m).mobility_report
    assert report["poc"]["platform"] == "t^2(⊥R) r^1(∥R)"  # Yang's generic rules
    assert any("never turns" in w and "parallelogram" in w for w in report["warnings"])
