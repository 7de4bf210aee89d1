"""Yang's position-and-orientation characteristic (POC) sets.

The POC set of a link relative to another (Yang 2018, ch. 3-6) lists the
independent directions in which it can translate (``t``) and rotate (``r``),
written ``t^a(dir) r^b(dir)``, together with its *independent dimension*: a
revolute pair at a distance from the reference point ``o'`` produces a
translation that depends on its rotation ("derived"), so ``R`` is
``t^1(⊥(R,ρ)) r^1(∥R)`` of dimension 1 and ``R∥R`` is ``t^2(⊥R) r^1(∥R)`` of
dimension 2. Directions: ``∥R`` parallel to the (common) revolute axes, ``⊥R``
the plane of motion, ``⊥(R,ρ)`` normal to the plane of the axis and ``o'``,
``∥X`` along the slide axis of P pair ``X``, ``∥◇(X,Y)`` the plane spanned by
two slide axes.

Rules (planar R and P pairs; seed-math 3.3-3.4)
------------------------------------------------
* A serial chain's POC is the **union** of its pairs' POC sets; a parallel
  connection's is the **intersection** of its branches'.
* Labels: ``r^1 ∪ r^b = r^1``; translations add up to the plane
  (``t^1(u) ∪ t^1(w) = t^2`` for different directions, and two distinct R
  axes give ``t^2(⊥R)``); ``r^1 ∩ r^0 = r^0``, ``t^2 ∩ t^1(u) = t^1(u)``,
  ``t^1(u) ∩ t^1(w) = t^0``. An intersection made of elements both sets
  share (a common pin, a common slide direction) is their span, label
  included.
* Dimensions are those of the spans of the pairs' motions for generic
  geometry. Only *structural* coincidences count: pairs of one pin are coaxial,
  P pairs on links that cannot turn relative to each other with parallel axes
  slide along one direction. A union's dimension is
  ``dim A + dim B - dim(A ∩ B)``, at most 3 (2 without rotation); an
  intersection keeps what both sets necessarily share (common elements,
  ``dim A + dim B - 3`` in general position, the translations of a set that
  cannot turn). So ``R∥R∥R`` has dimension 3, ``P-P-P`` 2 and a four-bar's
  coupler ``(R∥R) ∩ (R∥R)`` 1.

Metric special geometry (a parallelogram, collinear pins) is outside the
rules on purpose: the numeric twist-space check (:mod:`topo.structure.mobility`)
catches it, and the report says where the two differ.

The mechanism is cut into single open chains (SOCs, "branches") following
the loop order: the first loop is split in two at the output link (or
halfway), and each later loop adds the chain of its new pairs between links
already built. Each chain that closes a loop has Yang's
``ξ = dim(M_sub(p→q) ∪ M_SOC)``, where ``M_sub(p→q)`` is the POC of the chain's
end link relative to its start link in the mechanism built so far, reduced by
the series (∪) and parallel (∩) rules; a sub-mechanism that is not
series-parallel between the two links falls back on the rank of the same
structure at random geometry (:func:`generic_xi`), and the analysis says so.
The mobility is ``F = Σ f - Σ ξ`` (Yang 2018, ch. 6).

Toward spatial mechanisms the same structure holds: :class:`Direction` would
gain axis kinds (``∥◇(R1,R2)``, ``r^2``, ``r^3``), :func:`generic_rank` the
6-D counts, and the ambient dimension 3 becomes 6.

Examples
--------
>>> a, b, c = revolute("A"), revolute("B"), revolute("C")
>>> str(serial([a, b])), serial([a, b]).dim, serial([a, b, c]).dim
('t^2(⊥R) r^1(∥R)', 2, 3)
>>> coupler = intersection(serial([a, b]), serial([c, revolute("D")]))
>>> str(coupler), coupler.dim
('t^2(⊥R) r^1(∥R)', 1)
>>> str(prismatic("P1")), str(serial([prismatic("P1"), prismatic("P2")]))
('t^1(∥P1) r^0', 't^2(∥◇(P1,P2)) r^0')
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from topo.blocks import blocks_between
from topo.loops import Loop
from topo.model import JointKind, Mechanism
from topo.structure.mobility import loop_walk, numeric_label, rank_and_null

__all__ = [
    "Direction",
    "Generator",
    "PocSet",
    "ZERO",
    "revolute",
    "prismatic",
    "union",
    "intersection",
    "serial",
    "parallel",
    "generic_rank",
    "Branch",
    "decompose",
    "parallel_classes",
    "relative_poc",
    "structural_twists",
    "relative_space",
    "generic_xi",
    "PocAnalysis",
    "analyze_poc",
]

#: Largest independent dimension of a planar POC set (one rotation, two translations).
PLANAR_DIM = 3

#: Cross product below which two unit slide axes count as parallel.
PARALLEL_TOL = 1e-9


@dataclass(frozen=True, slots=True)
class Direction:
    """Qualifier of a translation (or rotation) element.

    ``kind`` is ``"plane"`` (``⊥R``, or ``∥◇(key)`` when spanned by slide axes
    only), ``"line"`` (``∥key``, a slide direction), ``"normal"`` (``⊥(R,ρ)``,
    the translation derived from a rotation about pin ``key``) or ``"axis"``
    (``∥R``, rotations).
    """

    kind: str
    key: str = ""

    def __str__(self) -> str:
        if self.kind == "plane":
            return f"∥◇({self.key})" if self.key else "⊥R"
        if self.kind == "line":
            return f"∥{self.key}"
        if self.kind == "normal":
            return "⊥(R,ρ)"
        return "∥R"


@dataclass(frozen=True, slots=True, order=True)
class Generator:
    """A structural element of a POC set: rotation about pin ``key`` (R) or
    translation along slide class ``key`` (P)."""

    kind: str
    key: str


PLANE = Direction("plane")
AXIS = Direction("axis")


@dataclass(frozen=True, slots=True)
class PocSet:
    """A POC set in Yang's notation with its independent dimension.

    Attributes
    ----------
    t, r : int
        Numbers of translation and rotation characteristics (the label).
    t_dir : Direction or None
        Qualifier of the translations (None when ``t == 0``).
    dim : int
        Independent dimension; ``t + r - dim`` elements are derived.
    generators : frozenset of Generator
        Pair motions known to lie in the set (pins, slide classes): the
        structural information the generic rules use.
    """

    t: int
    t_dir: Direction | None
    r: int
    dim: int
    generators: frozenset = frozenset()

    def __str__(self) -> str:
        t = f"t^{self.t}({self.t_dir})" if self.t else "t^0"
        r = f"r^{self.r}({AXIS})" if self.r else "r^0"
        return f"{t} {r}"

    @property
    def derived(self) -> int:
        """Number of derived (dependent) elements."""
        return self.t + self.r - self.dim

    @property
    def full(self) -> bool:
        """Every planar motion (dimension 3)."""
        return self.dim == PLANAR_DIM

    @property
    def all_translations(self) -> bool:
        """Contains every translation of the plane."""
        return self.full or (self.r == 0 and self.dim == 2)


#: The POC set of a rigid connection.
ZERO = PocSet(0, None, 0, 0)


def revolute(pin: str) -> PocSet:
    """POC set of an R pair about pin ``pin``: ``t^1(⊥(R,ρ)) r^1(∥R)``, dim 1."""
    return PocSet(1, Direction("normal", pin), 1, 1, frozenset({Generator("R", pin)}))


def prismatic(axis: str) -> PocSet:
    """POC set of a P pair sliding along class ``axis``: ``t^1(∥axis) r^0``, dim 1."""
    return PocSet(1, Direction("line", axis), 0, 1, frozenset({Generator("P", axis)}))


def generic_rank(generators: Iterable[Generator]) -> int:
    """Dimension of the span of pair motions at generic geometry.

    Rotations about distinct pins and translations along distinct slide
    classes: ``min(3, nR + min(2, nP))``, or ``min(2, nP)`` without rotations.

    >>> generic_rank([Generator("R", "A"), Generator("P", "u"), Generator("P", "w")])
    3
    >>> generic_rank([Generator("P", "u"), Generator("P", "w"), Generator("P", "x")])
    2
    """
    items = set(generators)
    n_r = sum(1 for g in items if g.kind == "R")
    n_p = min(2, sum(1 for g in items if g.kind == "P"))
    return min(PLANAR_DIM, n_r + n_p) if n_r else n_p


def _meet_t(a: PocSet, b: PocSet) -> tuple[int, Direction | None]:
    # label rule for translations under ∩ (seed-math 3.4)
    if not a.t or not b.t:
        return 0, None
    if a.t == 2 and b.t == 2:
        return 2, a.t_dir if a.t_dir == b.t_dir else PLANE
    if a.t == 2:
        return 1, b.t_dir
    if b.t == 2:
        return 1, a.t_dir
    return (1, a.t_dir) if a.t_dir == b.t_dir else (0, None)


def _join_t(a: PocSet, b: PocSet, rotates: bool) -> tuple[int, Direction | None]:
    # label rule for translations under ∪ (seed-math 3.3)
    if not a.t:
        t, d = b.t, b.t_dir
    elif not b.t:
        t, d = a.t, a.t_dir
    elif a.t == 1 and b.t == 1 and a.t_dir == b.t_dir:
        t, d = 1, a.t_dir
    elif a.t == 1 and b.t == 1 and a.t_dir.kind == "line" and b.t_dir.kind == "line":
        t, d = 2, Direction("plane", f"{a.t_dir.key},{b.t_dir.key}")
    elif (a.t == 2 and b.t == 2 and a.t_dir == b.t_dir
          or a.t == 2 and b.t == 1 and b.t_dir.kind == "line" and a.t_dir.key):
        t, d = 2, a.t_dir
    elif b.t == 2 and a.t == 1 and a.t_dir.kind == "line" and b.t_dir.key:
        t, d = 2, b.t_dir
    else:
        t, d = 2, PLANE
    if t == 2 and rotates:
        d = PLANE  # with rotations the translations fill the plane ⊥R
    return t, d


def _label(t: int, t_dir: Direction | None, r: int, dim: int, gens: frozenset) -> PocSet:
    if dim == 0:
        return ZERO
    if t + r < dim:  # the label must show at least the independent elements
        t, t_dir = dim - r, t_dir if t_dir is not None and t_dir.kind == "plane" else PLANE
    return PocSet(t, t_dir, r, dim, gens)


def intersection(a: PocSet, b: PocSet) -> PocSet:
    """POC set of a parallel connection of two branches (``a ∩ b``).

    >>> intersection(revolute("A"), prismatic("u")) == ZERO
    True
    >>> str(intersection(serial([prismatic("u"), prismatic("w")]), prismatic("u")))
    't^1(∥u) r^0'
    """
    if a.dim == 0 or b.dim == 0:
        return ZERO
    if a.full:
        return b
    if b.full:
        return a
    common = set(a.generators & b.generators)
    if a.all_translations:
        common |= {g for g in b.generators if g.kind == "P"}
    if b.all_translations:
        common |= {g for g in a.generators if g.kind == "P"}
    ta, tb = a.dim - a.r, b.dim - b.r  # dimensions of the pure translations in each
    if a.all_translations:
        shared_t = tb
    elif b.all_translations:
        shared_t = ta
    else:
        shared_t = max(0, ta + tb - 2, generic_rank(g for g in common if g.kind == "P"))
    if a.r and b.r:
        dim = max(a.dim + b.dim - PLANAR_DIM, shared_t, generic_rank(common))
    else:
        dim = shared_t
    dim = min(dim, a.dim, b.dim)
    if dim and generic_rank(common) == dim:
        # the shared elements account for the whole intersection: it is their span
        return serial(revolute(g.key) if g.kind == "R" else prismatic(g.key) for g in sorted(common))
    r = 1 if dim > shared_t else 0
    t, t_dir = _meet_t(a, b)
    return _label(t, t_dir, r, dim, frozenset(common))


def union(a: PocSet, b: PocSet) -> PocSet:
    """POC set of two chains in series (``a ∪ b``).

    >>> str(union(revolute("A"), prismatic("u"))), union(revolute("A"), prismatic("u")).dim
    ('t^2(⊥R) r^1(∥R)', 2)
    >>> union(revolute("A"), revolute("A")).dim  # coaxial: one motion
    1
    """
    if a.dim == 0:
        return b
    if b.dim == 0:
        return a
    r = max(a.r, b.r)
    dim = min(a.dim + b.dim - intersection(a, b).dim, PLANAR_DIM if r else 2)
    t, t_dir = _join_t(a, b, bool(r))
    return _label(t, t_dir, r, dim, a.generators | b.generators)


def serial(sets: Iterable[PocSet]) -> PocSet:
    """Union of the POC sets of a serial chain (identity: :data:`ZERO`)."""
    result = ZERO
    for item in sets:
        result = union(result, item)
    return result


def parallel(sets: Iterable[PocSet]) -> PocSet:
    """Intersection of the POC sets of parallel branches.

    >>> full = serial([revolute("A"), revolute("B"), revolute("C")])
    >>> parallel([full, full]).dim
    3
    """
    sets = list(sets)
    if not sets:
        raise ValueError("parallel() needs at least one branch")
    result = sets[0]
    for item in sets[1:]:
        result = intersection(result, item)
    return result


# ---------------------------------------------------------------------------
# Mechanisms: structural classes, branches, relative POC sets, ξ


def parallel_classes(mechanism: Mechanism, rigid: Iterable[str] = ()) -> dict[str, str]:
    """Slide class of every P pair: its own name or that of an earlier parallel one.

    Two P pairs slide along one direction for good when their axes are
    parallel in the reference pose and their links cannot turn relative to
    each other: joined by P pairs (or by ``rigid`` pairs, fixed drivers).
    """
    rigid = set(rigid)
    parent = {link.name: link.name for link in mechanism.links}

    def find(x: str) -> str:
        while parent[x] != x:
            parent[x] = parent[parent[x]]
            x = parent[x]
        return x

    for joint in mechanism.joints:
        if joint.kind is JointKind.P or joint.name in rigid:
            parent[find(joint.links[0])] = find(joint.links[1])
    classes: dict[str, str] = {}
    seen: list[tuple[str, tuple[float, float], str]] = []
    for joint in mechanism.joints:
        if joint.kind is not JointKind.P:
            continue
        group = find(joint.links[0])
        ux, uy = joint.axis
        for other_group, (vx, vy), name in seen:
            if other_group == group and abs(ux * vy - uy * vx) < PARALLEL_TOL:
                classes[joint.name] = name
                break
        else:
            classes[joint.name] = joint.name
            seen.append((group, (ux, uy), joint.name))
    return classes


def pair_sets(mechanism: Mechanism, rigid: Iterable[str] = ()) -> dict[str, PocSet]:
    """POC set of every pair (:data:`ZERO` for ``rigid`` ones)."""
    rigid = set(rigid)
    classes = parallel_classes(mechanism, rigid)
    # two R pins drawn at one point between the same two links (a redundant bearing) turn
    # about one axis for good: one axis key, so the rules see them coaxial
    axis: dict[tuple[frozenset, tuple[float, float]], str] = {}
    keys = {j.name: axis.setdefault((frozenset(j.links), j.at), j.pin)
            for j in mechanism.joints if j.kind is JointKind.R}
    return {
        j.name: ZERO if j.name in rigid
        else revolute(keys[j.name]) if j.kind is JointKind.R else prismatic(classes[j.name])
        for j in mechanism.joints
    }


@dataclass(frozen=True, slots=True)
class Branch:
    """A single open chain (SOC) of the decomposition.

    Attributes
    ----------
    joints : tuple of str
        Its pairs, in order from ``start`` to ``end``.
    start, end : str
        The links it joins (already built ones, except the first branch's end).
    loop : str or None
        The loop it closes, None for the opening branch and for chains that
        close no loop.
    """

    joints: tuple[str, ...]
    start: str
    end: str
    loop: str | None


def decompose(mechanism: Mechanism, loops: Sequence[Loop]) -> tuple[Branch, ...]:
    """Cut the mechanism into SOC branches following the loop order.

    The first loop holding the ground starts at the ground and is split at the
    output link if it lies on the loop, else halfway (a five-bar's first
    branch has three pairs). Each later loop, taken in order as soon as it
    touches what is built, adds its new pairs as chains between built links.
    Pairs in no loop come last, as open chains.

    >>> from topo.loader import load
    >>> from topo.loops import find_loops
    >>> m = load("five-bar")
    >>> [(b.joints, b.loop) for b in decompose(m, find_loops(m))]
    [(('A', 'B', 'C'), None), (('D', 'E'), 'L1')]
    """
    walks = {loop.id: loop_walk(mechanism, loop) for loop in loops}
    # the links a loop's pairs touch: through a pin of three or more links a loop
    # crosses the pin's first link too (u -> w through E of (ground, u, w) is E#2 - E),
    # so it reaches the built part there although that link is not among its own
    touches = {lid: {m.start for m in walk} | {m.end for m in walk} for lid, walk in walks.items()}
    in_loops = {move.pair for walk in walks.values() for move in walk}
    built_links: set[str] = set()
    built_pairs: set[str] = set()
    branches: list[Branch] = []
    # how many of each loop's pairs are not built yet, so that finding the loops a run
    # completes looks at the loops through the run's pairs only (linear in a long chain)
    position = {loop.id: i for i, loop in enumerate(loops)}
    users: dict[str, list[str]] = defaultdict(list)
    for lid, walk in walks.items():
        for pair in dict.fromkeys(move.pair for move in walk):
            users[pair].append(lid)
    missing = {lid: len({move.pair for move in walk}) for lid, walk in walks.items()}
    complete = {lid for lid, count in missing.items() if count == 0}

    def add(moves, loop_id):
        branches.append(Branch(tuple(m.pair for m in moves), moves[0].start, moves[-1].end, loop_id))
        for pair in {m.pair for m in moves} - built_pairs:
            for lid in users[pair]:
                missing[lid] -= 1
                if not missing[lid] and lid in waiting:
                    complete.add(lid)
        built_pairs.update(m.pair for m in moves)
        built_links.update(m.start for m in moves)
        built_links.update(m.end for m in moves)

    remaining = list(loops)
    waiting = {loop.id: loop for loop in loops}  # ``remaining`` by id
    if remaining:
        first = next((l for l in remaining if mechanism.ground in touches[l.id]), remaining[0])
        remaining.remove(first)
        complete.discard(first.id)
        del waiting[first.id]
        walk = walks[first.id]
        base = mechanism.ground if mechanism.ground in touches[first.id] else walk[0].start
        i0 = next(i for i, move in enumerate(walk) if move.start == base)
        walk = walk[i0:] + walk[:i0]
        ends = [move.end for move in walk[:-1]]
        out = mechanism.output
        split = ends.index(out) + 1 if out and out != base and out in ends else (len(walk) + 1) // 2
        add(walk[:split], None)
        add(walk[split:], first.id)
    else:
        built_links.add(mechanism.ground)

    def grow_open_chain() -> bool:
        # one chain of pairs outside every loop, from a built link outward
        for joint in mechanism.joints:
            if joint.name in built_pairs or joint.name in in_loops:
                continue
            a, b = joint.links
            if a not in built_links and b not in built_links:
                continue
            start, end = (a, b) if a in built_links else (b, a)
            chain = [(joint.name, start, end)]
            used = {joint.name}
            while end not in built_links:
                nxt = next((j for j in mechanism.joints if j.name not in built_pairs
                            and j.name not in in_loops and j.name not in used and end in j.links), None)
                if nxt is None:
                    break
                other = nxt.links[1] if nxt.links[0] == end else nxt.links[0]
                chain.append((nxt.name, end, other))
                used.add(nxt.name)
                end = other
            branches.append(Branch(tuple(c[0] for c in chain), start, chain[-1][2], None))
            built_pairs.update(used)
            built_links.update({start} | {c[2] for c in chain})
            return True
        return False

    while remaining:
        ready = next((l for l in remaining if built_links.intersection(touches[l.id])), None)
        if ready is None:
            if not grow_open_chain():  # cannot happen for a connected mechanism
                raise RuntimeError("loops not connected to the built part")
            continue
        remaining.remove(ready)
        complete.discard(ready.id)
        del waiting[ready.id]
        walk = walks[ready.id]
        new = [move.pair not in built_pairs for move in walk]
        if not any(new):
            continue
        i0 = next(i for i, move in enumerate(walk) if new[i] and move.start in built_links)
        walk, new = walk[i0:] + walk[:i0], new[i0:] + new[:i0]
        runs: list[list] = [[]]
        for move, fresh in zip(walk, new, strict=True):
            if runs[-1] and (not fresh or move.start in built_links):
                runs.append([])
            if fresh:
                runs[-1].append(move)
        runs = [run for run in runs if run]
        own = False  # whether a run is labelled with this loop yet
        for k, run in enumerate(runs):
            # A run that completes a loop still to come closes that loop, and its ξ is that
            # loop's (labelled with this one, the other was left with ξ = 0); this loop keeps
            # its first run that completes nothing else, or its last.
            other = _first_completed(run, built_pairs, users, missing, complete, waiting, position)
            if other is not None and (own or k < len(runs) - 1):
                remaining.remove(other)
                complete.discard(other.id)
                del waiting[other.id]
                add(run, other.id)
            else:
                own = True
                add(run, ready.id)
    while grow_open_chain():
        pass
    return tuple(branches)


def _first_completed(run, built_pairs: set[str], users: dict[str, list[str]], missing: dict[str, int],
                     complete: set[str], waiting: dict[str, Loop], position: dict[str, int]) -> Loop | None:
    """The first loop still waiting whose pairs are all built once ``run`` is (None if none).

    ``missing`` counts each loop's pairs not in ``built_pairs``; ``complete``
    holds the waiting loops with none missing; ``waiting`` maps the ids of
    the loops still to come to them; ``position`` gives each loop's place in the loop order.
    """
    fresh = {move.pair for move in run} - built_pairs
    hits: dict[str, int] = defaultdict(int)
    for pair in fresh:
        for lid in users[pair]:
            hits[lid] += 1
    done = [lid for lid in complete | {lid for lid, count in hits.items() if count == missing[lid]}
            if lid in waiting]
    return waiting[min(done, key=position.__getitem__)] if done else None


def _reduce_block(edges: list[tuple[str, str, PocSet]], x: str, y: str) -> PocSet | None:
    # series-parallel reduction of a two-terminal block; None when irreducible
    live = {i: list(edge) for i, edge in enumerate(edges)}
    fresh = len(live)
    while True:
        changed = False
        seen: dict[tuple[str, str], int] = {}
        for i in list(live):
            u, v, s = live[i]
            if u == v:  # a closed sub-chain on one link constrains nothing outside it
                del live[i]
                changed = True
                continue
            key = (u, v) if u <= v else (v, u)
            if key in seen:
                k = seen[key]
                live[k][2] = intersection(live[k][2], s)
                del live[i]
                changed = True
            else:
                seen[key] = i
        incident: dict[str, list[int]] = defaultdict(list)
        for i, (u, v, _) in live.items():
            incident[u].append(i)
            incident[v].append(i)
        for node, ids in incident.items():
            if node in (x, y) or len(ids) != 2:
                continue
            (u1, v1, s1), (u2, v2, s2) = live.pop(ids[0]), live.pop(ids[1])
            a = v1 if u1 == node else u1
            b = v2 if u2 == node else u2
            live[fresh] = [a, b, union(s1, s2)]
            fresh += 1
            changed = True
            break
        if not changed:
            break
    items = list(live.values())
    if len(items) == 1 and {items[0][0], items[0][1]} == {x, y}:
        return items[0][2]
    return None


def relative_poc(edges: Sequence[tuple[str, str, PocSet]], start: str, end: str) -> PocSet | None:
    """POC set of link ``end`` relative to link ``start`` in a sub-mechanism.

    ``edges`` are its pairs as ``(link, link, POC set)``. Blocks on the way
    from ``start`` to ``end`` are in series (∪); inside a block, parallel
    pairs are intersected and chains through links of two pairs united until
    one element is left. Returns None when a block is not series-parallel
    between its two terminals (a bridge), and for links not connected.

    >>> edges = [("g", "a", revolute("A")), ("a", "b", revolute("B")),
    ...          ("b", "c", revolute("C")), ("c", "g", revolute("D"))]
    >>> relative_poc(edges, "g", "b").dim
    1
    """
    if start == end:
        return ZERO
    graph: dict[str, set[str]] = {}
    for u, v, _ in edges:
        if u != v:
            graph.setdefault(u, set()).add(v)
            graph.setdefault(v, set()).add(u)
    # sorted neighbours: the search, hence the blocks, do not depend on hash order
    way = blocks_between({n: sorted(graph[n]) for n in graph}, start, end)
    if way is None:
        return None
    result = ZERO
    for block, enter, leave in way:
        inside = [e for e in edges if e[0] in block and e[1] in block]
        reduced = _reduce_block(inside, enter, leave)
        if reduced is None:
            return None
        result = union(result, reduced)
    return result


def structural_twists(mechanism: Mechanism, rigid: Iterable[str] = (), seed: int = 0) -> dict:
    """Twists of the pairs at random geometry with the mechanism's structure.

    Every pin at a random point (pairs of one pin stay coaxial), every slide
    class (:func:`parallel_classes`) along a random direction: what the set
    rules see, with the drawing forgotten.
    """
    classes = parallel_classes(mechanism, rigid)
    rng = np.random.default_rng(seed)
    points = {pin: rng.uniform(-1.0, 1.0, 2) for pin in mechanism.pins}
    angles = {cls: rng.uniform(0.0, np.pi) for cls in sorted(set(classes.values()))}
    twists = {}
    for j in mechanism.joints:
        if j.kind is JointKind.R:
            x, y = points[j.pin]
            twists[j.name] = np.array([1.0, y, -x])
        else:
            a = angles[classes[j.name]]
            twists[j.name] = np.array([0.0, np.cos(a), np.sin(a)])
    return twists


def relative_space(edges: Sequence[tuple], start, end):
    """Twists spanning the motion of node ``end`` relative to node ``start``.

    ``edges`` are ``(u, v, twist)`` with ``twist`` the pair's unit twist, or
    None for a rigid connection: each says ``V_v - V_u = twist · rate``. The
    result has one row per independent relative twist (shape ``(k, 3)``).
    """
    nodes = sorted({n for u, v, _ in edges for n in (u, v)} - {start}, key=str)
    col = {n: 3 * i for i, n in enumerate(nodes)}
    moving = [i for i, (_, _, tw) in enumerate(edges) if tw is not None]
    rate = {i: 3 * len(nodes) + k for k, i in enumerate(moving)}
    system = np.zeros((3 * len(edges), 3 * len(nodes) + len(moving)))
    for row, (u, v, tw) in enumerate(edges):
        block = slice(3 * row, 3 * row + 3)
        if v in col:
            system[block, col[v]:col[v] + 3] += np.eye(3)
        if u in col:
            system[block, col[u]:col[u] + 3] -= np.eye(3)
        if tw is not None:
            system[block, rate[row]] = -np.asarray(tw)
    if end not in col:
        return np.zeros((0, 3))
    null = rank_and_null(system)[2]
    return null[col[end]:col[end] + 3].T


def generic_xi(mechanism: Mechanism, built: Sequence[str], branch: Branch,
               rigid: Iterable[str] = (), seed: int = 0) -> int:
    """ξ of ``branch`` at random geometry with the mechanism's structure.

    The fallback of the sequential formula when the built sub-mechanism is not
    series-parallel between the branch's ends (:func:`structural_twists`).
    """
    rigid = set(rigid)
    twists = structural_twists(mechanism, rigid, seed)
    joints = {j.name: j for j in mechanism.joints}
    edges = [(*joints[p].links, None if p in rigid else twists[p]) for p in built]
    space = relative_space(edges, branch.start, branch.end)
    own = [twists[p] for p in branch.joints if p not in rigid]
    stacked = np.vstack([space] + ([np.array(own)] if own else []))
    return rank_and_null(stacked)[0] if stacked.size else 0


@dataclass(frozen=True, slots=True)
class PocAnalysis:
    """Yang's POC analysis of a mechanism.

    Attributes
    ----------
    branches : tuple of Branch
    sets : tuple of PocSet
        POC set of each branch (its end link relative to its start link).
    xi : tuple of int or None
        ξ of each branch that closes a loop (None for the others).
    loop_xi : dict
        ξ of each loop: the sum over the branches that close it.
    pairs : int
        Σ f: the pairs that move (all, less the ``rigid`` ones).
    dof : int
        ``F = Σ f - Σ ξ``.
    platform : PocSet or None
        POC set of the output link relative to the ground.
    platform_generic : tuple of (int, int, int) or None
        ``(t, r, dim)`` at random geometry, when the rules could not reduce
        the mechanism between the ground and the output.
    generic_branches : tuple of int
        Indices of branches whose ξ came from :func:`generic_xi`.
    """

    branches: tuple[Branch, ...]
    sets: tuple[PocSet, ...]
    xi: tuple[int | None, ...]
    loop_xi: dict
    pairs: int
    dof: int
    platform: PocSet | None = None
    platform_generic: tuple[int, int, int] | None = None
    generic_branches: tuple[int, ...] = ()


def analyze_poc(mechanism: Mechanism, loops: Sequence[Loop], *, rigid: Iterable[str] = (),
                branches: Sequence[Branch] | None = None) -> PocAnalysis:
    """Branches, POC sets, ξ per loop and ``F = Σ f - Σ ξ``.

    ``rigid`` pairs (fixed drivers) count as rigid connections, so the same
    call gives Yang's F* with ξ recomputed.

    >>> from topo.loader import load
    >>> from topo.loops import find_loops
    >>> m = load("lizard")
    >>> result = analyze_poc(m, find_loops(m))
    >>> result.loop_xi, result.dof
    ({'L1': 3, 'L2': 3, 'L3': 3, 'L4': 3}, 4)
    >>> analyze_poc(m, find_loops(m), rigid={"R1", "R2", "R3", "R4"}).loop_xi["L1"]
    1
    """
    rigid = set(rigid)
    branches = tuple(decompose(mechanism, loops) if branches is None else branches)
    elements = pair_sets(mechanism, rigid)
    joints = {j.name: j for j in mechanism.joints}
    built: list[str] = []
    edges: list[tuple[str, str, PocSet]] = []
    sets, xis, generic = [], [], []
    loop_xi = {loop.id: 0 for loop in loops}
    for index, branch in enumerate(branches):
        own = serial(elements[p] for p in branch.joints)
        xi = None
        if branch.loop is not None:
            if own.full:
                xi = PLANAR_DIM  # nothing can add to a full set
            else:
                sub = relative_poc(edges, branch.start, branch.end)
                if sub is None:
                    xi = generic_xi(mechanism, built, branch, rigid)
                    generic.append(index)
                else:
                    xi = union(sub, own).dim
            loop_xi[branch.loop] = loop_xi.get(branch.loop, 0) + xi
        sets.append(own)
        xis.append(xi)
        built.extend(branch.joints)
        edges.extend((joints[p].links[0], joints[p].links[1], elements[p]) for p in branch.joints)
    moving = sum(1 for j in mechanism.joints if j.name not in rigid)
    dof = moving - sum(x for x in xis if x is not None)
    platform = platform_generic = None
    out = mechanism.output
    if out and out != mechanism.ground:
        platform = relative_poc(edges, mechanism.ground, out)
        if platform is None:
            twists = structural_twists(mechanism, rigid)
            space = relative_space([(*joints[p].links, None if p in rigid else twists[p])
                                    for p in built], mechanism.ground, out)
            platform_generic = numeric_label(space)
    return PocAnalysis(branches, tuple(sets), tuple(xis), loop_xi, moving, dof,
                       platform, platform_generic, tuple(generic))
