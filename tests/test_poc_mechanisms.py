"""SOC decomposition, branch POC sets and Yang's sequential ξ on mechanisms.

Reference values: the format's section 3 example (five-bar), seed-math 2.2 and
2.4 (the lizard's SOCs, ξ and F*), and an independent cross-check of the set
rules against the rank of the same structure at random geometry.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from mechanisms import bundled_names
from topo.loader import load, load_text
from topo.loops import find_loops
from topo.structure.branches import decompose
from topo.structure.mobility import rank_and_null
from topo.structure.poc import analyze_poc, relative_poc, structural_twists
from topo.structure.pocsets import parallel_classes, revolute

DATA = Path(__file__).parent / "data"
DATA_FILES = sorted(DATA.glob("*.yaml"))


def test_five_bar_branches_match_the_spec_example():
    m = load("five-bar")
    result = analyze_poc(m, find_loops(m))
    assert [(b.joints, str(s), s.dim) for b, s in zip(result.branches, result.sets, strict=True)] == [
        (("A", "B", "C"), "t^2(⊥R) r^1(∥R)", 3),
        (("D", "E"), "t^2(⊥R) r^1(∥R)", 2),
    ]
    assert result.branches[0].end == m.output == "coupler_b"  # the output link ends branch 1
    assert result.loop_xi == {"L1": 3} and result.dof == 2
    assert str(result.platform) == "t^2(⊥R) r^1(∥R)" and result.platform.dim == 2


def test_lizard_socs_hold_only_new_pairs_and_follow_the_loop_order(lizard):
    # seed-math 2.2: SOC1 (R1 R2 R3), SOC2 (R4 R5), then the new pairs of each later loop
    m = lizard
    branches = decompose(m, find_loops(m))
    assert [b.joints for b in branches[:2]] == [("R1", "R2", "R3"), ("R4", "R5")]
    assert [set(b.joints) for b in branches[2:]] == [{"R7", "R8", "R10", "R11"},
                                                     {"R6", "R9", "R13", "R12"},
                                                     {"R14", "R16", "R15"}]
    assert [b.loop for b in branches] == [None, "L1", "L2", "L3", "L4"]
    every = [p for b in branches for p in b.joints]
    assert sorted(every) == sorted(j.name for j in m.joints)  # each pair in exactly one SOC


def test_lizard_xi_and_yang_f_star(lizard):
    # seed-math 2.4: ξ = [3,3,3,3], F = 4; drivers R1,R5,R11,R12 give F* = 0,
    # R1,R2,R3,R4 give ξ = [1,3,3,3] and F* = 2
    m = lizard
    loops = find_loops(m)
    plain = analyze_poc(m, loops)
    assert list(plain.loop_xi.values()) == [3, 3, 3, 3] and plain.dof == 4
    assert analyze_poc(m, loops, rigid={"R1", "R5", "R11", "R12"}).dof == 0
    bad = analyze_poc(m, loops, rigid={"R1", "R2", "R3", "R4"})
    assert list(bad.loop_xi.values()) == [1, 3, 3, 3] and bad.dof == 2


def test_every_branch_chain_is_connected_from_start_to_end():
    for source in [*bundled_names(), *DATA_FILES]:
        m = load(source)
        joints = {j.name: j for j in m.joints}
        for branch in decompose(m, find_loops(m)):
            at = branch.start
            for pair in branch.joints:
                a, b = joints[pair].links
                assert at in (a, b), (source, branch)
                at = b if at == a else a
            assert at == branch.end, (source, branch)


def test_relative_poc_reduces_series_and_parallel_and_refuses_a_bridge():
    r = {name: revolute(name) for name in "ABCDEFG"}
    chain = [("g", "x", r["A"]), ("x", "y", r["B"])]
    assert relative_poc(chain, "g", "y").dim == 2
    five_bar = chain + [("y", "z", r["C"]), ("z", "w", r["D"]), ("w", "g", r["E"])]
    assert relative_poc(five_bar, "g", "y").dim == 2  # R||R in parallel with R||R||R
    assert relative_poc(five_bar, "g", "g").dim == 0
    # Wheatstone bridge between g and y: not series-parallel
    bridge = [("g", "a", r["A"]), ("g", "b", r["B"]), ("a", "b", r["C"]),
              ("a", "y", r["D"]), ("b", "y", r["E"])]
    assert relative_poc(bridge, "g", "y") is None
    assert relative_poc(chain, "g", "nowhere") is None


def test_a_bridge_falls_back_on_the_generic_rank_and_agrees_with_the_jacobian(lizard):
    # the lizard plus a bar from crank g to crank j: its loop closes on the lizard,
    # which is not series-parallel between g and j
    text = (Path(lizard.source).read_text()
            .replace("  l: {}      # tail coupler, right", "  l: {}\n  bar: {}")
            .replace("  R16: {links: [k, l], at: [0.0, -10.845178177640113]}",
                     "  R16: {links: [k, l], at: [0.0, -10.845178177640113]}\n"
                     "  X1: {links: [g, bar], at: [-1.0, -9.0]}\n"
                     "  X2: {links: [bar, j], at: [1.5, -9.5]}"))
    text = text[:text.index("points:")]
    m = load_text(text, "lizard-with-bar.yaml")
    loops = find_loops(m)
    result = analyze_poc(m, loops)
    assert result.generic_branches  # the fallback was used, and the result is still right
    from topo.structure.mobility import analyze_mobility

    assert result.dof == analyze_mobility(m, loops).dof == 3


def _structural_dof(mechanism, seed: int) -> int:
    # mobility at random geometry with the same structure (pins coaxial, slide
    # classes parallel), from link twists: independent of loops and of the rules
    twists = structural_twists(mechanism, seed=seed)
    links = [l.name for l in mechanism.links if l.name != mechanism.ground]
    col = {name: 3 * i for i, name in enumerate(links)}
    j = len(mechanism.joints)
    system = np.zeros((3 * j, 3 * len(links) + j))
    for row, joint in enumerate(mechanism.joints):
        a, b = joint.links
        block = slice(3 * row, 3 * row + 3)
        if b in col:
            system[block, col[b]:col[b] + 3] += np.eye(3)
        if a in col:
            system[block, col[a]:col[a] + 3] -= np.eye(3)
        system[block, 3 * len(links) + row] = -twists[joint.name]
    return system.shape[1] - rank_and_null(system)[0]


#: Two pins drawn at one point (a redundant coaxial bearing) share one axis for
#: Yang's rules; the random geometry of the structural rank draws them apart.
COINCIDENT_PINS = {"redundant-bearing.yaml"}


@pytest.mark.slow
@pytest.mark.parametrize("source", [*bundled_names(), *[p.name for p in DATA_FILES if p.name not in COINCIDENT_PINS]])
def test_set_rules_equal_the_structural_rank(source):
    # Yang's rules are about structure: at random geometry they must agree with the rank
    m = load(DATA / source if source.endswith(".yaml") else source)
    assert analyze_poc(m, find_loops(m)).dof == _structural_dof(m, seed=1) == _structural_dof(m, seed=2)


def test_parallel_classes_need_parallel_axes_on_links_that_cannot_turn():
    text = """
name: two sliders
links: {ground: {}, block: {}, carriage: {}, arm: {}, runner: {}}
joints:
  S1: {type: P, links: [ground, block], at: [0, 0], axis: [1, 0]}
  S2: {type: P, links: [block, carriage], at: [1, 0], axis: [2, 0]}
  S3: {type: P, links: [block, carriage], at: [1, 1], axis: [0, 1]}
  H: {links: [carriage, arm], at: [2, 0]}
  S4: {type: P, links: [arm, runner], at: [3, 0], axis: [1, 0]}
"""
    m = load_text(text)
    classes = parallel_classes(m)
    assert classes["S2"] == "S1"  # parallel, on links joined by sliders only
    assert classes["S3"] == "S3"  # not parallel
    assert classes["S4"] == "S4"  # parallel, but the arm turns about H
    assert parallel_classes(m, rigid={"H"})["S4"] == "S1"  # unless H is fixed


def test_every_loop_has_the_xi_of_the_branch_that_closes_it():
    """Corpus seed 201: loops L4 and L5 both join l3 and l2; the two single-pair branches of
    L4's walk close one loop each, and the second is L5's (it used to show ξ = 0 while Σξ
    was right)."""
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).parent))
    from corpus import case

    from topo.analysis import Analysis
    from topo.loader import load_text

    m = load_text(case(201).text, "case-201.yaml")
    a = Analysis.of(m)
    poc = a.poc
    assert sum(poc.loop_xi.values()) == sum(x for x in poc.xi if x is not None)
    assert all(x >= 1 for x in poc.loop_xi.values()), poc.loop_xi
    assert poc.dof == a.mobility.dof  # Yang's count still agrees with the Jacobian rank
    closed = [b.loop for b in poc.branches if b.loop is not None]
    assert sorted(set(closed)) == sorted(loop.id for loop in a.loops)  # a branch closes each loop
