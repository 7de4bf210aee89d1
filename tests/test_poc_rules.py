"""Yang's POC set rules on sets alone (no geometry, no mechanism).

Reference values: seed-math sections 3.3 (serial union) and 3.4 (parallel
intersection), and the branch POC sets listed under table 3.8.
"""

from __future__ import annotations

import itertools

import pytest

from topo.structure.pocsets import (
    ZERO,
    Generator,
    PocSet,
    generic_rank,
    intersection,
    parallel,
    prismatic,
    revolute,
    serial,
    union,
)

R = [revolute(name) for name in ("A", "B", "C", "D", "E", "F")]
P = [prismatic(name) for name in ("u", "v", "w")]


@pytest.mark.parametrize(
    "chain, label, dim",
    [
        ([R[0]], "t^1(⊥(R,ρ)) r^1(∥R)", 1),
        ([R[0], R[1]], "t^2(⊥R) r^1(∥R)", 2),
        ([R[0], R[1], R[2]], "t^2(⊥R) r^1(∥R)", 3),
        ([R[0], R[1], R[2], R[3]], "t^2(⊥R) r^1(∥R)", 3),
        ([P[0]], "t^1(∥u) r^0", 1),
        ([P[0], P[1]], "t^2(∥◇(u,v)) r^0", 2),
        ([P[0], P[1], P[2]], "t^2(∥◇(u,v)) r^0", 2),
        ([R[0], P[0]], "t^2(⊥R) r^1(∥R)", 2),
        ([R[0], R[1], P[0]], "t^2(⊥R) r^1(∥R)", 3),
        ([R[0], P[0], P[1]], "t^2(⊥R) r^1(∥R)", 3),
    ],
)
def test_serial_chains_of_the_seed_table(chain, label, dim):
    # seed-math 3.3: the SOC table (R, R||R, R||R||R, P, P-P, R-P, R-R-P, P-P-P)
    result = serial(chain)
    assert (str(result), result.dim) == (label, dim)


def test_structural_coincidences_count_once():
    # pairs of one pin are coaxial, parallel sliders slide along one direction
    assert union(revolute("A"), revolute("A")).dim == 1
    assert union(prismatic("u"), prismatic("u")).dim == 1
    assert serial([revolute("A"), revolute("A"), revolute("B")]).dim == 2
    assert str(union(prismatic("u"), prismatic("u"))) == "t^1(∥u) r^0"


def test_derived_elements_are_label_minus_dimension():
    assert revolute("A").derived == 1  # t^1 depends on the rotation
    assert serial(R[:2]).derived == 1  # Yang: R||R has one derived translation
    assert serial(R[:3]).derived == 0
    assert prismatic("u").derived == 0


@pytest.mark.parametrize(
    "a, b, label",
    [
        # r^1 ∩ r^1 = r^1, r^1 ∩ r^0 = r^0 (seed-math 3.4)
        (serial(R[:2]), serial(R[2:4]), "t^2(⊥R) r^1(∥R)"),
        (serial([R[0], P[0]]), serial(P[:2]), "t^1(∥u) r^0"),
        # t^2 ∩ t^1(u) = t^1(u); t^1(u) ∩ t^1(w) = t^0
        (serial(P[:2]), P[0], "t^1(∥u) r^0"),
        (P[0], P[1], "t^0 r^0"),
    ],
)
def test_intersection_labels(a, b, label):
    assert str(intersection(a, b)) == label
    assert str(intersection(b, a)) == label


def test_intersection_dimensions_in_general_position():
    four_bar = intersection(serial(R[:2]), serial(R[2:4]))
    assert four_bar.dim == 1 and four_bar.r == 1  # the coupler turns about its instant centre
    five_bar = intersection(serial(R[:3]), serial(R[3:5]))
    assert five_bar.dim == 2 and str(five_bar) == "t^2(⊥R) r^1(∥R)"
    assert intersection(revolute("A"), serial(R[1:3])) == ZERO  # a pin off the line of two others
    # a branch sharing a pin keeps that rotation
    shared = intersection(serial([R[0], R[1]]), serial([R[0], R[2]]))
    assert shared.dim == 1 and Generator("R", "A") in shared.generators
    assert str(shared) == str(revolute("A"))  # exactly the common rotation, label included
    slide = intersection(serial([R[0], P[0]]), serial(P[:2]))
    assert (str(slide), slide.dim) == ("t^1(∥u) r^0", 1)
    # a rotation and a translation have nothing in common; translations meet in the plane
    assert intersection(revolute("A"), prismatic("u")) == ZERO
    assert intersection(serial(R[:2]), serial(P[:2])).dim == 1 and \
        intersection(serial(R[:2]), serial(P[:2])).r == 0


def test_full_sets_are_neutral_for_intersection_and_absorbing_for_union():
    full = serial(R[:3])
    for other in [R[0], P[0], serial(R[:2]), serial(P[:2]), ZERO]:
        assert intersection(full, other) == other
        assert union(full, other).dim == 3
    assert union(ZERO, R[0]) == R[0] and intersection(ZERO, R[0]) == ZERO


def test_union_and_intersection_are_commutative_and_bounded():
    sets = [R[0], R[1], P[0], P[1], serial(R[:2]), serial([R[0], P[0]]), serial(P[:2]),
            intersection(serial(R[:2]), serial(R[2:4])), serial(R[:3])]
    for a, b in itertools.product(sets, repeat=2):
        u, i = union(a, b), intersection(a, b)
        assert (u.dim, u.r, u.t) == (union(b, a).dim, union(b, a).r, union(b, a).t)
        assert (i.dim, i.r) == (intersection(b, a).dim, intersection(b, a).r)
        # Grassmann: dim(a ∪ b) + dim(a ∩ b) = dim a + dim b, below the ambient bound
        assert u.dim + i.dim == a.dim + b.dim or u.dim == (3 if u.r else 2)
        assert max(a.dim, b.dim) <= u.dim <= 3 and i.dim <= min(a.dim, b.dim)
        assert u.t + u.r >= u.dim and (i.dim == 0 or i.t + i.r >= i.dim)


def test_generic_rank_counts_distinct_elements():
    g = Generator
    assert generic_rank([]) == 0
    assert generic_rank([g("R", "A"), g("R", "B")]) == 2
    assert generic_rank([g("R", "A"), g("R", "B"), g("R", "C"), g("R", "D")]) == 3
    assert generic_rank([g("P", "u"), g("P", "v"), g("P", "w")]) == 2
    assert generic_rank([g("R", "A"), g("P", "u")]) == 2


def test_parallel_needs_a_branch_and_reduces_left_to_right():
    with pytest.raises(ValueError):
        parallel([])
    legs = [serial([revolute(f"{k}1"), revolute(f"{k}2"), revolute(f"{k}3")]) for k in "abc"]
    assert parallel(legs).dim == 3  # 3-RRR platform: t^2 r^1, dim 3
    rr = [serial([revolute(f"{k}1"), revolute(f"{k}2")]) for k in "abc"]
    assert parallel(rr) == ZERO  # three RR legs: a rigid triangle


def test_poc_set_is_immutable_and_prints_yang_notation():
    s = PocSet(2, None, 1, 2)
    with pytest.raises(AttributeError):
        s.dim = 3  # frozen
    assert str(ZERO) == "t^0 r^0"
