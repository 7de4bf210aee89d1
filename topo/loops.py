"""Independent loops of a mechanism.

The loops are a minimum cycle basis of the link-pin graph
(:mod:`topo.cycles`): ``v = j - n + 1`` cycles of least total length, which
for linkages are the "natural" loops a designer draws (for the robotic lizard,
exactly its four five-bars).

Order and orientation are fixed so that reports are stable: loops are sorted
by the file position of their earliest pin (ties broken by the next ones);
each loop starts at that pin and runs toward its earlier-listed neighbour.
``joints[i]`` connects ``links[i]`` and ``links[i + 1 mod k]``.

Each step of a loop also lists the *pairs* it crosses with a sign, the
relative motion of ``links[i + 1]`` with respect to ``links[i]``: through a
pin ``J`` of links ``(a, b, c)`` the step from b to c is ``J#2 - J`` (pair
rates are defined as motion of a pair's second link relative to its first).

Examples
--------
>>> from topo.loader import load
>>> [(l.id, l.kind, l.joints) for l in find_loops(load("five-bar"))]
[('L1', 'five-bar', ('A', 'B', 'C', 'D', 'E'))]
"""

from __future__ import annotations

from dataclasses import dataclass

from topo.cycles import minimum_cycle_basis
from topo.gcpause import paused
from topo.graph import link_node, pin_node
from topo.model import Mechanism

__all__ = ["Loop", "find_loops", "loop_kind"]

_NUMBER_WORDS = {2: "two", 3: "three", 4: "four", 5: "five", 6: "six", 7: "seven",
                 8: "eight", 9: "nine", 10: "ten", 11: "eleven", 12: "twelve"}


def loop_kind(links: int) -> str:
    """Name of a loop of ``links`` links.

    >>> loop_kind(5), loop_kind(14)
    ('five-bar', '14-bar')
    """
    return f"{_NUMBER_WORDS.get(links, str(links))}-bar"


@dataclass(frozen=True, slots=True)
class Loop:
    """One independent loop.

    Attributes
    ----------
    id : str
        ``"L1"``, ``"L2"``, ... in loop order.
    links : tuple of str
    joints : tuple of str
        Pin names; ``joints[i]`` connects ``links[i]`` and ``links[i + 1]``.
    kind : str
        ``"four-bar"``, ``"five-bar"``, ...
    steps : tuple of tuple of (str, int)
        For each joint, the signed pairs giving the motion of
        ``links[i + 1]`` relative to ``links[i]``.
    """

    id: str
    links: tuple[str, ...]
    joints: tuple[str, ...]
    kind: str
    steps: tuple[tuple[tuple[str, int], ...], ...]

    @property
    def pairs(self) -> tuple[str, ...]:
        """Every pair the loop moves through, in loop order, without repeats."""
        return tuple(dict.fromkeys(name for step in self.steps for name, _ in step))


def _step(mechanism: Mechanism, pin: str, before: str, after: str,
          pairs_of: dict[str, list[str]] | None = None) -> tuple[tuple[str, int], ...]:
    """Signed pairs of pin ``pin`` for the motion of ``after`` relative to ``before``.

    ``pairs_of`` maps each pin to its pairs in file order (:func:`pin_pairs`; found here if not given).
    """
    members = mechanism.pin_links(pin)
    pairs = (pairs_of or pin_pairs(mechanism))[pin]

    def rel(link: str) -> tuple[tuple[str, int], ...]:
        # motion of `link` relative to the pin's first link
        if link == members[0]:
            return ()
        return ((pairs[members.index(link) - 1], 1),)

    return tuple(rel(after)) + tuple((name, -sign) for name, sign in rel(before))


def pin_pairs(mechanism: Mechanism) -> dict[str, list[str]]:
    """The pairs of every pin, in file order (a pin through k links has k - 1)."""
    out: dict[str, list[str]] = {}
    for joint in mechanism.joints:
        out.setdefault(joint.pin, []).append(joint.name)
    return out


@paused()
def find_loops(mechanism: Mechanism) -> tuple[Loop, ...]:
    """Return the independent loops of ``mechanism``, ordered and oriented.

    The basis size is checked against ``v = j - n + 1``.
    """
    # the link-pin graph of topo.graph, as plain adjacency lists (no networkx import)
    graph: dict = {link_node(link.name): [] for link in mechanism.links}
    for pin in mechanism.pins:
        graph[pin_node(pin)] = [link_node(link) for link in mechanism.pin_links(pin)]
        for link in mechanism.pin_links(pin):
            graph[link_node(link)].append(pin_node(pin))
    pin_order = {pin: i for i, pin in enumerate(mechanism.pins)}
    pairs_of = pin_pairs(mechanism)
    cycles = minimum_cycle_basis(graph)
    expected = len(mechanism.joints) - len(mechanism.links) + 1
    if len(cycles) != expected:  # a bug, not a user error: both count the same graph
        raise RuntimeError(f"cycle basis has {len(cycles)} loops, v = j - n + 1 = {expected}")
    oriented = []
    for cycle in cycles:
        around: dict = {}
        for a, b in cycle:
            around.setdefault(a, []).append(b)
            around.setdefault(b, []).append(a)
        pins = sorted((n[1] for n in around if n[0] == "pin"), key=pin_order.__getitem__)
        start = pins[0]
        walk = [pin_node(start)]
        # the two link neighbours of the start pin; go toward the earlier-listed next pin
        heads = []
        for link in around[pin_node(start)]:
            nxt = next(p for p in around[link] if p != pin_node(start))
            heads.append((pin_order[nxt[1]], link))
        heads.sort()
        prev, node = pin_node(start), heads[0][1]
        while node != pin_node(start):
            walk.append(node)
            nxt = next(n for n in around[node] if n != prev)
            prev, node = node, nxt
        joints = tuple(n[1] for n in walk[0::2])
        links_after = [n[1] for n in walk[1::2]]  # links[i + 1]
        links = tuple([heads[1][1][1]] + links_after[:-1])
        steps = tuple(
            _step(mechanism, pin, links[i], links[(i + 1) % len(links)], pairs_of)
            for i, pin in enumerate(joints)
        )
        key = sorted(pin_order[p] for p in joints)
        oriented.append((key, joints, links, steps))
    oriented.sort(key=lambda item: item[0])
    return tuple(
        Loop(f"L{i + 1}", links, joints, loop_kind(len(links)), steps)
        for i, (_, joints, links, steps) in enumerate(oriented)
    )
