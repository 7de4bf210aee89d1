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
    candidates: dict[int, int] = {}  # edge bits -> length
    for root in branch:
        dist, mask, order = {root: 0}, {root: 0}, [(0, 0, root)]
        tick, done = 0, set()
        while order:  # Dijkstra with the path to each node as edge bits
            d, _, node = heapq.heappop(order)
            if node in done:
                continue
            done.add(node)
            for other, index in adjacency[node]:
                nd = d + weight[index]
                if other not in dist or nd < dist[other]:
                    dist[other], mask[other] = nd, mask[node] | (1 << index)
                    tick += 1
                    heapq.heappush(order, (nd, tick, other))
        for index, (a, b, _) in enumerate(edges):
            bit = 1 << index
            if a not in mask or b not in mask:
                continue  # another component
            if mask[a] & bit or mask[b] & bit or mask[a] & mask[b]:
                continue  # a tree edge, or paths that share a start: found from another root
            cycle = mask[a] ^ mask[b] ^ bit
            candidates.setdefault(cycle, dist[a] + dist[b] + weight[index])
    basis: dict[int, int] = {}  # pivot bit -> reduced vector
    chosen: list[int] = []
    # shortest first; among equally short cycles the one whose edges come first in the
    # graph's order (for a mechanism: the file's order), so ties never depend on a hash seed
    for cycle, _ in sorted(candidates.items(), key=lambda item: (item[1], _bits(item[0]))):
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
    result = []
    for cycle in chosen:
        original = []
        for index in _bits(cycle):  # its edges in the graph's order
            original.extend(edges[index][2])
        result.append(original)
    return result
