"""Canonical form and automorphisms of small multigraphs.

Two graphs are isomorphic exactly when their *canonical forms* are equal: a
form computed from the graph alone, whatever the labels of its vertices. The
graphs here are small (a contracted chain has at most ``2 (L - 1)`` vertices
for ``L`` loops), so plain individualisation-refinement is enough:

1. the vertices are split into cells by an equitable refinement (two vertices
   stay together while they have the same number of edges into every cell);
2. while a cell has several vertices, each of them in turn is individualised
   (put in a cell of its own, first) and the partition refined again;
3. every discrete partition reached is a labelling; the canonical form is the
   least adjacency matrix over them, and the labellings that reach it differ
   by exactly the automorphisms of the graph.

A graph is a symmetric matrix of edge multiplicities, ``a[i][i]`` counting
the loops at vertex ``i`` (each adds two to its degree).

Examples
--------
A four-cycle drawn with two different labellings:

>>> square = ((0, 1, 0, 1), (1, 0, 1, 0), (0, 1, 0, 1), (1, 0, 1, 0))
>>> other = ((0, 0, 1, 1), (0, 0, 1, 1), (1, 1, 0, 0), (1, 1, 0, 0))
>>> canonical_form(square).form == canonical_form(other).form
True
>>> len(canonical_form(square).automorphisms)
8
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

__all__ = ["Canonical", "canonical_form"]

Matrix = Sequence[Sequence[int]]


@dataclass(frozen=True, slots=True)
class Canonical:
    """The canonical form of a multigraph.

    Attributes
    ----------
    form : tuple of int
        The upper triangle (diagonal included, row by row) of the adjacency
        matrix in canonical order: equal for isomorphic graphs only.
    order : tuple of int
        ``order[k]`` is the vertex of the input that comes k-th.
    automorphisms : tuple of tuple of int
        Every automorphism as a permutation of canonical positions
        (``p[k]`` is the image of position k), the identity first.
    """

    form: tuple[int, ...]
    order: tuple[int, ...]
    automorphisms: tuple[tuple[int, ...], ...]


def _refine(a: Matrix, cells: list[list[int]]) -> list[list[int]]:
    """Split cells until every vertex of a cell has the same edge counts into every cell."""
    while True:
        split: list[list[int]] = []
        for cell in cells:
            if len(cell) == 1:
                split.append(cell)
                continue
            signature = {v: tuple(sum(a[v][w] for w in other) for other in cells) for v in cell}
            for value in sorted(set(signature.values()), reverse=True):
                split.append([v for v in cell if signature[v] == value])
        if len(split) == len(cells):
            return split
        cells = split


def _upper(a: Matrix, order: Sequence[int]) -> tuple[int, ...]:
    n = len(order)
    return tuple(a[order[i]][order[j]] for i in range(n) for j in range(i, n))


def canonical_form(a: Matrix) -> Canonical:
    """Canonical form, canonical order and automorphisms of the multigraph ``a``."""
    n = len(a)
    if n == 0:
        return Canonical((), (), ((),))
    degree = [sum(row) + row[i] for i, row in enumerate(a)]
    start: dict[tuple[int, int], list[int]] = {}
    for v in range(n):
        start.setdefault((degree[v], a[v][v]), []).append(v)
    leaves: list[tuple[tuple[int, ...], tuple[int, ...]]] = []

    def search(cells: list[list[int]]) -> None:
        cells = _refine(a, cells)
        target = next((i for i, cell in enumerate(cells) if len(cell) > 1), None)
        if target is None:
            order = tuple(cell[0] for cell in cells)
            leaves.append((_upper(a, order), order))
            return
        for v in cells[target]:
            rest = [w for w in cells[target] if w != v]
            search(cells[:target] + [[v], rest] + cells[target + 1:])

    search([start[key] for key in sorted(start, reverse=True)])
    form = min(form for form, _ in leaves)
    best = [order for f, order in leaves if f == form]
    first = best[0]
    position = {v: k for k, v in enumerate(first)}
    # order maps position -> vertex; another best order o gives the automorphism k -> position[o[k]]
    automorphisms = tuple(dict.fromkeys(tuple(position[o[k]] for k in range(n)) for o in best))
    return Canonical(form, first, automorphisms)
