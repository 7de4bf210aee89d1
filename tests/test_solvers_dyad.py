"""Closed-form dyads: every case of seed-math table 1.4, both modes, and the degenerate ones.

Each case is a five-bar file drawn (by Norton's corrected half-angle form,
seed-math 1.3(b), computed here independently of topo) in the mode under
test at a nearby pose, then solved at the case's crank angles through the
assembly; positions and angles are compared with the table.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from solvers import circle_intersection
from solvers.base import Cycle, LoopProblem, Status, Term
from solvers.dyad import DyadRPR, DyadRRP, DyadRRR, RigidClosure
from topo.analysis import assembly_plan, solve_pose
from topo.errors import UnreachableError
from topo.loader import load_text


def norton(lengths, t2, t5, sigma):
    """Apex of the five-bar by the corrected half-angle form (seed-math 1.3 b), degrees in."""
    l1, l2, l3, l4, l5 = lengths
    t2, t5 = math.radians(t2), math.radians(t5)
    k1 = l5 * math.sin(t5) - l2 * math.sin(t2)
    k2 = l1 + l5 * math.cos(t5) - l2 * math.cos(t2)
    e = 2 * k1 * l3
    d = (l4 ** 2 - l3 ** 2 - k1 ** 2 - k2 ** 2 - 2 * k2 * l3) / 2
    f = (l4 ** 2 - l3 ** 2 - k1 ** 2 - k2 ** 2 + 2 * k2 * l3) / 2
    delta = max(e * e - 4 * d * f, 0.0)
    first, second = (-e - sigma * math.sqrt(delta), 2 * d), (2 * f, -e + sigma * math.sqrt(delta))
    num, den = max(first, second, key=lambda p: math.hypot(*p))
    t3 = 2 * math.atan2(num, den)
    ax, ay = l2 * math.cos(t2), l2 * math.sin(t2)
    return (ax + l3 * math.cos(t3), ay + l3 * math.sin(t3))


def five_bar(lengths, t2, t5, sigma):
    """A five-bar file drawn at cranks (t2, t5) in mode sigma (A = crank-2 pivot at the origin)."""
    l1, l2, l3, l4, l5 = lengths
    b = (l2 * math.cos(math.radians(t2)), l2 * math.sin(math.radians(t2)))
    d = (l1 + l5 * math.cos(math.radians(t5)), l5 * math.sin(math.radians(t5)))
    c = norton(lengths, t2, t5, sigma)
    assert abs(math.dist(b, c) - l3) < 1e-9 and abs(math.dist(c, d) - l4) < 1e-9
    return load_text(f"""
name: case
links: {{ground: {{}}, crank_a: {{}}, coupler_a: {{}}, coupler_b: {{}}, crank_b: {{}}}}
joints:
  A: {{links: [ground, crank_a], at: [0, 0]}}
  B: {{links: [crank_a, coupler_a], at: [{b[0]!r}, {b[1]!r}]}}
  C: {{links: [coupler_a, coupler_b], at: [{c[0]!r}, {c[1]!r}]}}
  D: {{links: [coupler_b, crank_b], at: [{d[0]!r}, {d[1]!r}]}}
  E: {{links: [ground, crank_b], at: [{l1!r}, 0]}}
actuators:
  A: {{toward: B}}
  E: {{toward: D}}
""")


PAPER = (4, 2, 3, 3, 2)
#: case: lengths, theta2, theta5, a drawable pose nearby, {sigma: (theta3, theta4, P)} (seed-math table 1.4)
TABLE = {
    "C1 home": (PAPER, 110, 70, (100, 80), {
        +1: (26.532631, 153.467369, (2.000000, 3.219508)),
        -1: (-26.532631, -153.467369, (2.000000, 0.539263))}),
    "C2 symmetric": (PAPER, 90, 45, (100, 60), {
        +1: (18.644389, 149.005511, (2.842563, 2.959080)),
        -1: (-30.994489, -161.355611, (2.571651, 0.455133))}),
    "C3 asymmetric": ((4, 2.5, 3.2, 2.7, 1.8), 100, 80, (110, 70), {
        +1: (24.005775, 132.482139, (2.489094, 3.763871)),
        -1: (-40.532458, -149.008821, (1.998001, 0.382407))}),
    "C4 asymmetric": ((5, 3, 4, 4.5, 2.5), 75, 100, (80, 90), {
        +1: (63.714071, 116.644187, (2.547861, 6.484158)),
        -1: (-76.833703, -129.763819, (1.687570, -0.997075))}),
    "C5 near-singular": (PAPER, 150, 84.974928, (130, 70), {
        +1: (12.844104, -173.772764, (1.192885, 1.666897)),
        -1: (6.227236, -167.155896, (1.250248, 1.325416))}),
    "C6 A = 0": (PAPER, math.degrees(math.atan2(1, -2)), 90, (130, 80), {
        +1: (21.624634, 180.0, (1.0, 2.0)),
        -1: (0.0, -158.375366, (1.211146, 0.894427))}),
    "C7 crossed tips": ((1, 2, 3, 3, 2), 45, 135, (50, 130), {
        +1: (-107.742393, -72.257607, (0.5, -1.443095)),
        -1: (107.742393, 72.257607, (0.5, 4.271522))}),
}


def _angle_close(a, b, tol):
    return abs(math.remainder(a - b, 360.0)) < tol


@pytest.mark.parametrize("sigma", [+1, -1])
@pytest.mark.parametrize("case", list(TABLE))
def test_table_cases(case, sigma):
    lengths, t2, t5, (r2, r5), modes = TABLE[case]
    m = five_bar(lengths, r2, r5, sigma)
    sol = solve_pose(m, {"A": t2, "E": t5})
    t3, t4, apex = modes[sigma]
    b, c, d = (sol.joints[k][0] for k in "BCD")
    assert c == pytest.approx(apex, abs=2e-6)
    assert _angle_close(math.degrees(math.atan2(c[1] - b[1], c[0] - b[0])), t3, 2e-6)
    assert _angle_close(math.degrees(math.atan2(c[1] - d[1], c[0] - d[0])), t4, 2e-6)
    # the crank tips are where the table puts R2 and R4
    l1, l2, _, _, l5 = lengths
    assert b == pytest.approx([l2 * math.cos(math.radians(t2)), l2 * math.sin(math.radians(t2))], abs=1e-12)
    assert d == pytest.approx([l1 + l5 * math.cos(math.radians(t5)), l5 * math.sin(math.radians(t5))], abs=1e-12)
    assert sol.residual[0] < 1e-12
    # the mode is the drawing's: the apex keeps its side of the line from B to D
    cross = (d[0] - b[0]) * (c[1] - b[1]) - (d[1] - b[1]) * (c[0] - b[0])
    assert np.sign(cross) == sigma


def test_a_equal_zero_is_exact():
    """C6: θ4 = π is a root; the printed formula loses 2e-8 there, the circle form none."""
    m = five_bar(PAPER, 130, 80, +1)
    sol = solve_pose(m, {"A": math.degrees(math.atan2(1, -2)), "E": 90})
    assert np.abs(sol.joints["C"][0] - [1.0, 2.0]).max() < 1e-14


def test_d_equal_zero_is_exact():
    """θ3 = π is a root (the coupler at A points straight back along -x): no division by zero."""
    lengths = (1, 2, 3, 3, 2)
    apex = (-3.0, 2.0)                    # A-tip (0, 2) plus 3 along -x
    (dx, dy), reach, _ = circle_intersection((1.0, 0.0), apex, 2.0, 3.0, +1)
    assert reach
    t5 = math.degrees(math.atan2(dy, dx - 1.0))
    b, d = (0.0, 2.0), (float(dx), float(dy))
    sigma = int(np.sign((d[0] - b[0]) * (apex[1] - b[1]) - (d[1] - b[1]) * (apex[0] - b[0])))
    m = five_bar(lengths, 95, t5 + 3, sigma)
    sol = solve_pose(m, {"A": 90.0, "E": t5})
    assert np.abs(sol.joints["C"][0] - apex).max() < 1e-12


def test_stretched_singularity_closes_with_both_modes_together():
    """C8: d = L3 + L4 exactly (Δ = -1.8e-30 by round-off): closed, both modes at the same apex."""
    for sigma in (+1, -1):
        sol = solve_pose(five_bar(PAPER, 110, 70, sigma), {"A": 120.0, "E": 60.0})
        assert sol.joints["C"][0] == pytest.approx([2.0, math.sqrt(3.0)], abs=1e-6)
        assert sol.margin["L1"][0] < 1e-9


def test_unreachable_case_reports_the_gap():
    """C9: the crank tips are 7.909022 apart, the couplers reach 6."""
    m = five_bar(PAPER, 110, 70, +1)
    with pytest.raises(UnreachableError) as info:
        solve_pose(m, {"A": 160.0, "E": 0.0})
    assert info.value.loop == "L1" and info.value.gap == pytest.approx(1.909022, abs=1e-6)
    sol = assembly_plan(m).solve({"A": 160.0, "E": 0.0})
    assert sol.status["L1"][0] == Status.UNREACHABLE and not sol.reachable[0]
    assert np.allclose(sol.joints["C"][0], m.joint("C").at)     # the reference position, not NaN


def test_indeterminate_case():
    """C10: the tips coincide and L3 = L4: the coupler pair can spin."""
    m = five_bar(PAPER, 110, 70, +1)
    with pytest.raises(UnreachableError, match="indeterminate"):
        solve_pose(m, {"A": 0.0, "E": 180.0})
    sol = assembly_plan(m).solve({"A": 0.0, "E": 180.0})
    assert sol.status["L1"][0] == Status.INDETERMINATE and sol.gap["L1"][0] == 0.0


def test_too_close_tips_are_unreachable_with_the_inner_gap():
    lengths = (1, 2, 3, 1.5, 2)
    m = five_bar(lengths, 120, 60, +1)
    # the crank circles (radius 2 about (0, 0) and (1, 0)) cross at (0.5, 1.936): tips nearly coincide
    t2, t5 = 75.0, 104.0
    a = (2 * math.cos(math.radians(t2)), 2 * math.sin(math.radians(t2)))
    b = (1 + 2 * math.cos(math.radians(t5)), 2 * math.sin(math.radians(t5)))
    assert math.dist(a, b) < 1.5 - 0.1        # closer than |L3 - L4| allows
    sol = assembly_plan(m).solve({"A": t2, "E": t5})
    assert sol.status["L1"][0] == Status.UNREACHABLE
    assert sol.gap["L1"][0] == pytest.approx(1.5 - math.dist(a, b), abs=1e-12)


def test_vectorized_over_a_grid_with_reachable_mask_and_margin():
    m = five_bar(PAPER, 110, 70, +1)
    plan = assembly_plan(m)
    t2 = np.linspace(45, 160, 60)[:, None]
    t5 = np.linspace(0, 135, 50)[None, :]
    sol = plan.solve({"A": t2, "E": t5})
    assert sol.samples == 3000
    tips = np.stack([2 * np.cos(np.radians(t2)) - 4 - 2 * np.cos(np.radians(t5)),
                     2 * np.sin(np.radians(t2)) - 2 * np.sin(np.radians(t5))])
    d = np.hypot(*np.broadcast_arrays(*tips)).ravel()
    assert np.array_equal(sol.reachable, d <= 6.0)
    margin = np.minimum(6.0 - d, d)           # to the stretched or to the folded singularity (L3 = L4)
    assert np.allclose(sol.margin["L1"][sol.reachable], margin[sol.reachable], atol=1e-12)
    assert np.allclose(sol.gap["L1"][~sol.reachable], (d - 6.0)[~sol.reachable], atol=1e-12)
    assert np.all(np.isfinite(sol.joints["C"]))


# -- the solvers on bare problems ------------------------------------------------------
def test_circle_intersection_sides():
    (x, y), reach, margin = circle_intersection((0, 0), (2, 0), 1.5, 1.5, +1)
    assert reach and y > 0 and x == pytest.approx(1.0)
    (x, y), _, _ = circle_intersection((0, 0), (2, 0), 1.5, 1.5, -1)
    assert y < 0
    (x, y), reach, margin = circle_intersection((0, 0), (4, 0), 1.5, 1.5, +1)
    assert not reach and margin == pytest.approx(-1.0) and (x, y) == (0, 0)


def test_rrp_circle_line_both_modes():
    """Slider-crank: a crank pin at the origin, a rod of 3, a slider on the line y = 0.5."""
    for s_ref in (+1.0, -1.0):   # drawn with the slider right, or left, of the crank pin
        x_ref = s_ref * math.sqrt(9 - 0.25)
        # crank pin + rod = slider point on the line: c + R v - s w = 0 with c = pin - line base
        problem = LoopProblem(("rod",), ("D",), (Cycle((Term((x_ref, 0.5), angle=0),
                                                         Term(None, slide=0, direction="w", sign=-1)), "c0"),),
                              reference={"c0": (-x_ref, -0.5), "w": (1.0, 0.0)})
        assert DyadRRP().supports(problem) and not DyadRRR().supports(problem)
        # the crank pin moves to (0.4, 1.2): the slider point is then 0.4 + s_ref sqrt(9 - 0.7^2) right
        cx = np.array([-x_ref + 0.4, -x_ref + 0.4])
        cy = np.array([-0.5 + 1.2, -0.5 + 3.8])
        r = DyadRRP().solve(problem, {"c0": (cx, cy), "w": (1.0, 0.0)}, scale=5.0)
        assert r.status.tolist() == [Status.CLOSED, Status.UNREACHABLE]
        expected = 0.4 + s_ref * math.sqrt(9 - 0.7 ** 2)
        assert x_ref + r.slides[0][0] == pytest.approx(expected, abs=1e-12)
        assert r.gap[1] == pytest.approx(3.3 - 3.0, abs=1e-12)


def test_rpr_inverted_slider():
    """A link through a slot: |v + s u| equals the span between the two pivots."""
    v, u = (1.0, 1.0), (1.0, 0.0)
    problem = LoopProblem(("b",), ("J",), (Cycle((Term(v, angle=0), Term(u, angle=0, slide=0)), "c0"),),
                          reference={"c0": (-1.0, -1.0)})
    assert DyadRPR().supports(problem)
    r = DyadRPR().solve(problem, {"c0": (np.array([-2.0, -0.5]), np.array([0.0, 0.0]))}, scale=3.0)
    # span 2: |(1 + s, 1)| = 2 -> s = sqrt(3) - 1 (the mode drawn with v.u > 0); span 0.5 < 1: open
    assert r.status.tolist() == [Status.CLOSED, Status.UNREACHABLE]
    assert r.slides[0][0] == pytest.approx(math.sqrt(3) - 1, abs=1e-12)
    assert r.gap[1] == pytest.approx(0.5, abs=1e-12)


def test_rigid_closure_accepts_only_matching_lengths():
    problem = LoopProblem(("b",), (), (Cycle((Term((3.0, 4.0), angle=0),), "c0"),), reference={"c0": (-3.0, -4.0)})
    assert RigidClosure().supports(problem)
    r = RigidClosure().solve(problem, {"c0": (np.array([-5.0, -5.0]), np.array([0.0, 1.0]))}, scale=10.0)
    assert r.status.tolist() == [Status.CLOSED, Status.UNREACHABLE]
    assert (r.rotations[0][0][0], r.rotations[0][1][0]) == pytest.approx((0.6, -0.8))
    assert r.gap[1] == pytest.approx(math.hypot(5, 1) - 5, abs=1e-12)
