"""A fast minimum cycle basis for the sparse graphs of linkages.

A *minimum cycle basis* (MCB) is a basis of the cycle space whose cycles
have the least total length; for a linkage its cycles are the loops a
designer draws. networkx's de Pina implementation takes minutes on a chain of
a hundred coupled loops, so topo uses Horton's algorithm on a reduced graph:

1. Trees hanging off the graph are pruned (they are in no cycle) and every
   chain of degree-2 nodes is contracted into one weighted edge, so only the
   branch nodes remain (a bell-crank, the ground...).
2. From every branch node a shortest-path tree gives Horton's candidates
   ``P(r, x) + (x, y) + P(y, r)`` for every edge ``(x, y)``; each is a set of
   edges, held as the bits of a Python integer.
3. The candidates are taken shortest first and kept when independent of the
   ones kept before (Gaussian elimination over GF(2) on those integers), until
   there are ``E - V + 1`` of them.

Horton (1987) showed that the candidates contain a minimum cycle basis, so
the greedy choice is one. Ties between cycles of one length are broken by the
order of the graph's nodes (for a mechanism, the file's order), never by hash
order, so the basis is the same under every ``PYTHONHASHSEED``. The cycles are returned as edge lists of the
original graph. Plain Python: no networkx import is needed.

References
----------
Horton, J. D. (1987) "A polynomial-time algorithm to find the shortest cycle
basis of a graph", *SIAM J. Comput.* 16(2), 358-366.

Examples
--------
>>> import networkx as nx
>>> g = nx.Graph([(0, 1), (1, 2), (2, 3), (3, 0), (0, 2)])
>>> sorted(len(c) for c in minimum_cycle_basis(g))
[3, 3]
"""

from __future__ import annotations

import heapq
from collections.abc import Hashable, Iterable, Mapping

__all__ = ["minimum_cycle_basis"]

Node = Hashable


def _reduce(graph) -> tuple[list[Node], list[tuple[Node, Node, list[tuple[Node, Node]]]]]:
    """Branch nodes and the weighted edges between them (each with its original edges)."""
    # neighbours in insertion order (dicts, not sets): the basis must not depend on hash seeds
    core = {node: dict.fromkeys(n for n in graph[node] if n != node) for node in graph}
    leaves = [node for node, near in core.items() if len(near) < 2]
    while leaves:  # prune trees: they are in no cycle
        node = leaves.pop()
        for other in core.pop(node, ()):
            core[other].pop(node, None)
            if len(core[other]) < 2:
                leaves.append(other)
    if not core:
        return [], []
    branch = [n for n, near in core.items() if len(near) != 2]
    if not branch:  # a single ring: any node will do
        branch = [next(iter(core))]
    is_branch = set(branch)
    edges, seen = [], set()
    for start in branch:
        for first in core[start]:
            if (start, first) in seen:
                continue
            path, prev, node = [(start, first)], start, first
            while node not in is_branch:
                nxt = next(n for n in core[node] if n != prev)
                path.append((node, nxt))
                prev, node = node, nxt
            seen.add((start, first))
            seen.add((node, prev))
            edges.append((start, node, path))
    return branch, edges


def _bits(vector: int) -> tuple[int, ...]:
    """Indices of the set bits of ``vector``, lowest first.

    >>> _bits(0b10110)
    (1, 2, 4)
    """
    out = []
    while vector:
        low = vector & -vector
        out.append(low.bit_length() - 1)
        vector ^= low
    return tuple(out)


def _components(nodes: list[Node], edges: list[tuple[Node, Node, list]]) -> int:
    parent = {n: n for n in nodes}

    def root(n: Node) -> Node:
        while parent[n] != n:
            parent[n] = parent[parent[n]]
            n = parent[n]
        return n

    for a, b, _ in edges:
        parent[root(a)] = root(b)
    return len({root(n) for n in nodes})


def minimum_cycle_basis(graph: Mapping[Node, Iterable[Node]]) -> list[list[tuple[Node, Node]]]:
    """A minimum cycle basis of an undirected simple graph, each cycle as a list of edges.

    ``graph`` maps each node to its neighbours: a ``networkx.Graph`` or a
    plain dict of lists (so that solving, which needs the loops, does not
    have to import networkx).
    """
    branch, edges = _reduce(graph)
    if not edges:
        return []
    rank = len(edges) - len(branch) + _components(branch, edges)
    adjacency: dict[Node, list[tuple[Node, int]]] = {n: [] for n in branch}
    for index, (a, b, _) in enumerate(edges):
        adjacency[a].append((b, index))
        if a != b:
            adjacency[b].append((a, index))
    weight = [len(path) for _, _, path in edges]
    # Horton's candidates up to a radius, doubled until they hold a basis: every candidate no
    # longer than the radius is found (both its ends lie within it), so the greedy choice over
    # them is the one over all candidates; a linkage's loops are short, so most roots reach
    # only their neighbourhood.
    radius = 4 * max(weight)
    total = sum(weight)
    while True:
        chosen = _greedy(_candidates(branch, edges, adjacency, weight, radius), rank, radius)
        if len(chosen) == rank or radius >= total:
            break
        radius *= 2
    result = []
    for cycle in chosen:
        original = []
        for index in _bits(cycle):
            original.extend(edges[index][2])
        result.append(original)
    return result


def _candidates(branch: list[Node], edges: list[tuple[Node, Node, list]], adjacency: Mapping[Node, list],
                weight: list[int], radius: int) -> dict[int, int]:
    """Horton's candidate cycles (edge bits -> length) from shortest-path trees cut at ``radius``.

    Each tree keeps, per node, the edge to its parent and the first edge out of the root: an
    edge is in the tree when it is one of its ends' parent edge, and the paths to its two ends
    share an edge when they leave the root by the same one. A candidate's edge bits are built
    only for the cycles kept.
    """
    candidates: dict[int, int] = {}
    for root in branch:
        dist = {root: 0}
        parent: dict[Node, tuple[Node, int]] = {root: (root, -1)}
        first = {root: -1}
        order = [(0, 0, root)]
        tick, done = 0, set()
        while order:  # Dijkstra, ties in the order the nodes were reached
            d, _, node = heapq.heappop(order)
            if node in done:
                continue
            done.add(node)
            for other, index in adjacency[node]:
                nd = d + weight[index]
                if nd <= radius and (other not in dist or nd < dist[other]):
                    dist[other], parent[other] = nd, (node, index)
                    first[other] = index if node == root else first[node]
                    tick += 1
                    heapq.heappush(order, (nd, tick, other))
        seen = set()
        for node in dist:
            for _, index in adjacency[node]:
                if index in seen:
                    continue
                seen.add(index)
                a, b, _ = edges[index]
                if a not in dist or b not in dist:
                    continue  # beyond the radius, or another component
                if parent[a][1] == index or parent[b][1] == index:
                    continue  # a tree edge
                if first[a] == first[b] and not (a == root and b == root):
                    continue  # paths that share a start: found from another root
                cycle = 1 << index
                for end in (a, b):
                    while end != root:
                        end, up = parent[end]
                        cycle ^= 1 << up
                candidates.setdefault(cycle, dist[a] + dist[b] + weight[index])
    return candidates


def _greedy(candidates: Mapping[int, int], rank: int, radius: int) -> list[int]:
    """Independent candidates no longer than ``radius``, shortest first, until ``rank`` of them."""
    basis: dict[int, int] = {}  # pivot bit -> reduced vector
    chosen: list[int] = []
    # shortest first; among equally short cycles the one whose edges come first in the
    # graph's order (for a mechanism: the file's order), so ties never depend on a hash seed
    short = [(length, _bits(cycle), cycle) for cycle, length in candidates.items() if length <= radius]
    for _, _, cycle in sorted(short):
        vector = cycle
        while vector:
            pivot = vector.bit_length() - 1
            if pivot not in basis:
                basis[pivot] = vector
                chosen.append(cycle)
                break
            vector ^= basis[pivot]
        if len(chosen) == rank:
            break
    return chosen
