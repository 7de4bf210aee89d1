"""Contracted graphs: kinematic chains with their binary links taken out.

In the graph of a kinematic chain (a vertex per link, an edge per pair) every
binary link lies on a path of binary links between two links of degree three
or more. Replacing each such path by one edge leaves the *contracted graph*:
a connected multigraph (parallel edges and loops allowed) whose vertices all
have degree at least 3 and whose cycle rank is the chain's number of loops
``L = j - n + 1``, so it has at most ``2 (L - 1)`` vertices and
``3 (L - 1)`` edges. A chain is its contracted graph with a number of binary
links on each edge (:mod:`topo.synthesis.atlas`).

The contracted graphs of rank L are grown from those of rank L - 1 by adding
one edge between two *points*, each a vertex or a new vertex on an edge, or
by hanging a new loop on a point through a new edge (a "lollipop"): removing
an edge that is in a cycle, then the vertices left with one edge and the
vertices left with two, undoes one of these steps, so every graph of rank L
is reached. Duplicates are removed by canonical form
(:mod:`topo.synthesis.canonical`). Rank 1 is the bare cycle, which has no
vertex at all.

Examples
--------
>>> [len(contracted_graphs(rank)) for rank in (1, 2, 3)]
[1, 3, 15]
>>> theta = next(g for g in contracted_graphs(2) if g.vertices == 2 and not g.loops)
>>> theta.classes, len(theta.automorphisms)
(((0, 1, 3),), 2)
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

from topo.synthesis.canonical import canonical_form

__all__ = ["Contracted", "contracted_graphs"]


@dataclass(frozen=True, slots=True)
class Contracted:
    """A contracted graph in canonical order.

    Attributes
    ----------
    matrix : tuple of tuple of int
        Edge multiplicities; ``matrix[i][i]`` counts the loops at ``i``.
    classes : tuple of (int, int, int)
        ``(u, v, m)``, ``u <= v``: m parallel edges between u and v (loops
        when ``u == v``), row by row.
    automorphisms : tuple of tuple of int
        Vertex permutations preserving the matrix, identity first.
    """

    matrix: tuple[tuple[int, ...], ...]
    classes: tuple[tuple[int, int, int], ...]
    automorphisms: tuple[tuple[int, ...], ...]

    @property
    def vertices(self) -> int:
        """Number of links of degree three or more."""
        return len(self.matrix)

    @property
    def loops(self) -> int:
        """Number of loop edges (a path of binary links from a link back to itself)."""
        return sum(self.matrix[i][i] for i in range(self.vertices))

    @property
    def degrees(self) -> tuple[int, ...]:
        """Degree of each vertex (a loop counts twice)."""
        return tuple(sum(row) + row[i] for i, row in enumerate(self.matrix))

    @property
    def separable(self) -> bool:
        """True when one vertex cuts the graph (a loop, or a cut vertex).

        The chains made from it are *fractionated*: a link splits them into
        parts that move apart, each with its own degrees of freedom.
        """
        n = self.vertices
        if self.loops:  # its vertex parts the loop's binary links from the rest
            return True
        for cut in range(n):
            rest = [v for v in range(n) if v != cut]
            seen, todo = {rest[0]}, [rest[0]]
            while todo:
                u = todo.pop()
                for w in rest:
                    if w not in seen and self.matrix[u][w]:
                        seen.add(w)
                        todo.append(w)
            if len(seen) < len(rest):
                return True
        return False


#: The rank-1 graph: a cycle with no vertex (the chain is a single loop).
BARE_CYCLE = Contracted((), (), ((),))


def _canonical(matrix: list[list[int]]) -> Contracted:
    canon = canonical_form(matrix)
    order = canon.order
    n = len(order)
    m = tuple(tuple(matrix[order[i]][order[j]] for j in range(n)) for i in range(n))
    classes = tuple((i, j, m[i][j]) for i in range(n) for j in range(i, n) if m[i][j])
    return Contracted(m, classes, canon.automorphisms)


def _grow(graph: Contracted) -> list[list[list[int]]]:
    """Every graph one rank up reached by one edge or one lollipop (labelled, with duplicates)."""
    n = graph.vertices
    out = []

    def base(extra: int) -> list[list[int]]:
        return [list(row) + [0] * extra for row in graph.matrix] + [[0] * (n + extra) for _ in range(extra)]

    def subdivide(m: list[list[int]], u: int, v: int, new: int) -> None:
        # one copy of edge u-v becomes u-new-v (a loop u-u becomes u-new twice)
        m[u][v] -= 1
        if u != v:
            m[v][u] -= 1
        m[u][new] += 1
        m[new][u] += 1
        m[v][new] += 1
        m[new][v] += 1

    def link(m: list[list[int]], p: int, q: int) -> None:
        m[p][q] += 1
        if p != q:
            m[q][p] += 1

    # points: the vertices, and one new vertex on each edge class
    if n == 0:  # the bare cycle: new vertices on it only
        m = [[1]]
        link(m, 0, 0)
        out.append(m)                     # figure eight
        out.append([[0, 3], [3, 0]])      # theta
        out.append([[1, 1], [1, 1]])      # dumbbell: a loop hung on the cycle
        return out
    classes = graph.classes
    for p in range(n):
        for q in range(p, n):
            m = base(0)
            link(m, p, q)
            out.append(m)
        m = base(1)
        link(m, p, n)
        link(m, n, n)
        out.append(m)                     # lollipop on a vertex
    for c, (u, v, mult) in enumerate(classes):
        for p in range(n):                # a vertex to a point on c
            m = base(1)
            subdivide(m, u, v, n)
            link(m, p, n)
            out.append(m)
        m = base(1)
        subdivide(m, u, v, n)
        link(m, n, n)
        out.append(m)                     # a loop on a point of c
        m = base(2)
        subdivide(m, u, v, n)
        link(m, n, n + 1)
        link(m, n + 1, n + 1)
        out.append(m)                     # lollipop on a point of c
        m = base(2)
        subdivide(m, u, v, n)
        subdivide(m, n, v, n + 1)
        link(m, n, n + 1)
        out.append(m)                     # two points on one edge of c, joined
        for d in range(c, len(classes)):
            x, y, _ = classes[d]
            if d == c and mult < 2:
                continue
            m = base(2)
            subdivide(m, u, v, n)
            subdivide(m, x, y, n + 1)
            link(m, n, n + 1)
            out.append(m)                 # points on two different edges
    return out


@cache
def contracted_graphs(rank: int) -> tuple[Contracted, ...]:
    """Every contracted graph of cycle rank ``rank`` (>= 1), without repeats.

    Ordered by number of vertices, then canonical form.
    """
    if rank < 1:
        raise ValueError("a contracted graph has rank 1 or more")
    if rank == 1:
        return (BARE_CYCLE,)
    found: dict[tuple, Contracted] = {}
    for graph in contracted_graphs(rank - 1):
        for matrix in _grow(graph):
            g = _canonical(matrix)
            found.setdefault((g.vertices, g.matrix), g)
    return tuple(found[key] for key in sorted(found))
