"""Blocks (biconnected components) of a plain graph, and the blocks between two nodes.

A *block* is a maximal set of nodes that stays connected when any one node is
removed (a single edge that is no part of a cycle is a block of two nodes).
Blocks meet at cut nodes and form a tree, so the blocks between two nodes are
one path of it. The POC analysis (:func:`topo.structure.poc.relative_poc`)
composes them in series. Plain Python, iterative (a chain of thousands of
loops recurses nowhere): Hopcroft and Tarjan's depth-first search with
low points.

References
----------
Hopcroft, J. and Tarjan, R. (1973) "Algorithm 447: efficient algorithms for
graph manipulation", *Commun. ACM* 16(6), 372-378.

Examples
--------
Two triangles sharing node 2, and a tail 4-5:

>>> graph = {0: [1, 2], 1: [0, 2], 2: [0, 1, 3, 4], 3: [2, 4], 4: [2, 3, 5], 5: [4]}
>>> sorted(sorted(b) for b in blocks(graph))
[[0, 1, 2], [2, 3, 4], [4, 5]]
>>> [(sorted(b), enter, leave) for b, enter, leave in blocks_between(graph, 0, 5)]
[([0, 1, 2], 0, 2), ([2, 3, 4], 2, 4), ([4, 5], 4, 5)]
"""

from __future__ import annotations

from collections import deque
from collections.abc import Hashable, Iterable, Iterator, Mapping
from typing import Any

__all__ = ["blocks", "blocks_between"]


def blocks(graph: Mapping[Hashable, Iterable[Hashable]]) -> list[set[Hashable]]:
    """The blocks of an undirected simple graph given as adjacency lists (both directions)."""
    order: dict[Hashable, int] = {}
    low: dict[Hashable, int] = {}
    found: list[set[Hashable]] = []
    for root in graph:
        if root in order:
            continue
        order[root] = low[root] = 0
        counter = 1
        edges: list[tuple[Hashable, Hashable]] = []
        stack: list[tuple[Hashable, Hashable | None, Iterator[Hashable]]] = [(root, None, iter(graph[root]))]
        while stack:
            node, parent, neighbours = stack[-1]
            advanced = False
            for other in neighbours:
                if other in (parent, node):
                    continue
                if other not in order:
                    edges.append((node, other))
                    order[other] = low[other] = counter
                    counter += 1
                    stack.append((other, node, iter(graph[other])))
                    advanced = True
                    break
                if order[other] < order[node]:  # a back edge up the tree
                    edges.append((node, other))
                    low[node] = min(low[node], order[other])
            if advanced:
                continue
            stack.pop()
            if parent is None:
                continue
            low[parent] = min(low[parent], low[node])
            if low[node] >= order[parent]:  # parent cuts node's subtree off: pop its block
                block: set[Hashable] = set()
                while True:
                    u, v = edges.pop()
                    block.update((u, v))
                    if (u, v) == (parent, node):
                        break
                found.append(block)
    return found


def blocks_between(graph: Mapping[Hashable, Iterable[Hashable]], start: Hashable,
                   end: Hashable) -> list[tuple[set[Hashable], Hashable, Hashable]] | None:
    """The blocks on the way from ``start`` to ``end``, in order, each with the nodes it is entered and left by.

    None when the two are not connected; ``start == end`` gives no block.
    """
    if start not in graph or end not in graph:
        return None
    if start == end:
        return []
    found = blocks(graph)
    member: dict[Hashable, list[int]] = {}
    for i, block in enumerate(found):
        for node in block:
            member.setdefault(node, []).append(i)
    # breadth-first search on the block-cut tree: ("node", n) - ("block", i)
    begin: tuple[str, Any] = ("node", start)
    goal: tuple[str, Any] = ("node", end)
    parent: dict[tuple[str, Any], tuple[str, Any] | None] = {begin: None}
    queue = deque([begin])
    while queue:
        current = queue.popleft()
        if current == goal:
            break
        kind, key = current
        if kind == "node":
            nexts: list[tuple[str, Any]] = [("block", i) for i in member.get(key, ())]
        else:
            nexts = [("node", n) for n in found[key]]
        for item in nexts:
            if item not in parent:
                parent[item] = current
                queue.append(item)
    if goal not in parent:
        return None
    chain: list[tuple[str, Any]] = []
    at: tuple[str, Any] | None = goal
    while at is not None:
        chain.append(at)
        at = parent[at]
    chain.reverse()  # node, block, node, block, ..., node
    return [(found[chain[k][1]], chain[k - 1][1], chain[k + 1][1])
            for k in range(1, len(chain), 2)]
