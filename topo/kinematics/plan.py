"""The assembly plan: the order in which a mechanism's links are found.

A mechanism is assembled link by link from the ground. Each link has a
rotation and a translation from its reference pose (its body frame is the
world frame there). The plan, built once per mechanism, is a sequence of
typed steps (:mod:`topo.kinematics.steps`):

1. **turn**: an R actuator fixes the rotation of its driven link relative to
   its base (``θ_driven - θ_base = v - v_ref``); links joined by a P pair
   turn together, so rotations belong to *groups* of links;
2. **place**: a link whose rotation is known and that shares a pin with a
   placed link is placed;
3. **close**: a cycle through placed links with only two unknowns left (two
   rotations, or a rotation and a slide) is closed in closed form
   (:mod:`solvers.dyad`): the lizard's four five-bars one by one, a Watt or
   Stephenson six-bar's loops one after another; what remains (a 3-RRR
   platform, a Stephenson III driven at its far link) is closed as one
   coupled problem by the Newton solver (:mod:`solvers.newton`), and the
   steps repeat.

The planner finds the small cycles on a contracted graph where every placed
link is merged into one node.

Each closure is a :class:`solvers.base.LoopProblem`; the step records which
solver closes it (``auto``: analytic before numeric) and which of the
mechanism's loops are complete after it.

Examples
--------
>>> from topo.loader import load
>>> from topo.kinematics.actuation import drives
>>> from topo.loops import find_loops
>>> m = load("four-bar")
>>> planner = Planner(m, drives(m, m.actuators), body_sites(m), find_loops(m), 1.0, "auto").run()
>>> [step.kind.value for step in planner.steps]
['turn', 'place', 'close']
>>> planner.steps[-1].solver, planner.steps[-1].loops
('dyad-rrr', ('L1',))
"""

from __future__ import annotations

import heapq
from collections.abc import Iterable, Mapping

import solvers as solver_registry
from solvers.base import Cycle, LoopProblem, Relation, Term, Vector
from topo.errors import MechanismFileError, Problem, UsageError
from topo.kinematics.actuation import Drive
from topo.kinematics.steps import (
    PLACED,
    Close,
    DrivenSlide,
    Edge,
    LinkNode,
    Node,
    PinEdge,
    PinNode,
    Place,
    PlacedPoint,
    RelationValue,
    Rotation,
    Slide,
    SlideDirection,
    SlideEdge,
    Step,
    Turn,
    TurnedSegment,
    Unknown,
    Via,
    Walk,
)
from topo.loops import Loop
from topo.model import JointKind, Mechanism

__all__ = ["Planner", "body_sites", "Sites", "reference_parameters"]

#: Where an edge comes in :meth:`Planner.edges`: ``(0, pin, link on it)`` or ``(1, P pair)``, as indexes.
EdgeKey = tuple[int, ...]

#: Body-frame coordinates of every site (pin, P pair, point) on every link: ``(link, site) -> (x, y)``.
Sites = Mapping[tuple[str, str], tuple[float, float]]


def body_sites(mechanism: Mechanism) -> dict[tuple[str, str], tuple[float, float]]:
    """Body-frame coordinates of every site on every link, as drawn.

    The body frame is the world frame of the reference pose, so a site's
    coordinates are its ``at``.
    """
    local: dict[tuple[str, str], tuple[float, float]] = {}
    for joint in mechanism.joints:
        for link in joint.links:
            local[(link, joint.pin)] = joint.at
    for point in mechanism.points:
        local[(point.link, point.name)] = point.at
    return local


# --------------------------------------------------------------------------
# the planner
# --------------------------------------------------------------------------
class Planner:
    """Builds the steps (the planning state: known rotations, placed links).

    Parameters
    ----------
    mechanism : Mechanism
    drive_list : tuple of Drive
        The actuators, in the order their values arrive.
    local : Sites
        Body-frame coordinates of the sites (:func:`body_sites`, or with
        length overrides).
    loops : tuple of Loop
    scale : float
        Size of the mechanism (for the singular-pose warning).
    preference : str
        ``"auto"`` or the name of the solver for every closure.

    Attributes
    ----------
    steps : list of Step
    warnings : list of str
    group : dict of str to str
        The rotation group of each link (named after its first link; the
        ground's group after the ground).
    """

    def __init__(self, mechanism: Mechanism, drive_list: tuple[Drive, ...], local: Sites,
                 loops: tuple[Loop, ...], scale: float, preference: str):
        self.m = mechanism
        self.drives = drive_list
        self.local = local
        self.loops = loops
        self.scale = scale
        self.preference = preference
        self.warnings: list[str] = []
        self.steps: list[Step] = []
        self.kind = {j.pin: j.kind for j in mechanism.joints}
        self.p_joint = {j.name: j for j in mechanism.joints if j.kind is JointKind.P}
        self.drive_index = {d.name: i for i, d in enumerate(drive_list)}
        # links joined by P pairs always turn together: one rotation per group
        parent = {link.name: link.name for link in mechanism.links}

        def root(x: str) -> str:
            while parent[x] != x:
                x = parent[x]
            return x

        order = {link.name: i for i, link in enumerate(mechanism.links)}
        for joint in self.p_joint.values():
            a, b = sorted((root(joint.links[0]), root(joint.links[1])), key=order.__getitem__)
            parent[b] = a
        ground_root = root(mechanism.ground)
        # the ground's group has the ground's (null) rotation: name it after the ground
        self.group = {name: (mechanism.ground if root(name) == ground_root else root(name)) for name in parent}
        self.known_groups = {mechanism.ground}
        self.placed = {mechanism.ground}
        self.closed: set[str] = set()
        self.r_pins = [p for p in mechanism.pins if self.kind[p] is JointKind.R]
        # the indexes that keep planning near-linear in the mechanism's size (see _close_search)
        self.members: dict[str, list[str]] = {}
        for name, g in self.group.items():
            self.members.setdefault(g, []).append(name)
        self.link_order = order
        self.pin_index = {p: i for i, p in enumerate(mechanism.pins)}
        self.p_index = {name: i for i, name in enumerate(self.p_joint)}
        self.p_of_link: dict[str, list[str]] = {}
        for joint in self.p_joint.values():
            for link in dict.fromkeys(joint.links):
                self.p_of_link.setdefault(link, []).append(joint.name)
        self.drives_of_group: dict[str, list[int]] = {}
        for i, d in enumerate(drive_list):
            if d.kind is JointKind.R:
                for g in dict.fromkeys((self.group[d.base], self.group[d.driven])):
                    self.drives_of_group.setdefault(g, []).append(i)
        self.loops_of_link: dict[str, list[int]] = {}
        self.missing = []
        for i, loop in enumerate(loops):
            links = set(loop.links)
            self.missing.append(len(links - self.placed))
            for link in links:
                self.loops_of_link.setdefault(link, []).append(i)
        self.ready = [i for i, count in enumerate(self.missing) if count == 0]
        # what propagation and the cycle search look at again (everything, at first)
        self.drive_todo = set(range(len(drive_list)))
        self.link_todo = {link.name for link in mechanism.links}
        self.dirty = {link.name for link in mechanism.links}
        self.component: dict[str, int] = {}
        self.component_links: dict[int, list[str]] = {}
        self.component_cycle: dict[int, tuple[int, EdgeKey, Walk] | None] = {}
        self.next_component = 0
        self.cycle_heap: list[tuple[int, EdgeKey, int]] = []
        self.checked = False

    # -- helpers -----------------------------------------------------------
    def fail(self, message: str) -> MechanismFileError:
        path = f"actuators.{self.m.actuators[0].joint}" if self.m.actuators else ""
        line, col = self.m.location(path)
        return MechanismFileError([Problem(self.m.source, line, col, message)])

    def placed_source(self, pin: str) -> str | None:
        return next((l for l in self.m.pin_links(pin) if l in self.placed), None)

    def newly_closed(self) -> tuple[str, ...]:
        """Loops whose links are all placed now and were not before (in the loops' order)."""
        done = tuple(self.loops[i].id for i in sorted(self.ready) if self.loops[i].id not in self.closed)
        self.ready = []
        self.closed.update(done)
        return done

    def mark_placed(self, link: str) -> None:
        """Record ``link`` as placed: its loops, neighbours and component are looked at again."""
        self.placed.add(link)
        for i in self.loops_of_link.get(link, ()):
            self.missing[i] -= 1
            if self.missing[i] == 0:
                self.ready.append(i)
        self.dirty.add(link)
        for pin in self.m.link_pins(link):
            if self.kind[pin] is JointKind.R:
                self.link_todo.update(l for l in self.m.pin_links(pin) if l not in self.placed)
        for name in self.p_of_link.get(link, ()):
            self.link_todo.update(l for l in self.p_joint[name].links if l not in self.placed)

    def mark_known(self, group: str) -> None:
        """Record the rotation of ``group`` as known."""
        self.known_groups.add(group)
        self.drive_todo.update(self.drives_of_group.get(group, ()))
        self.link_todo.update(self.members[group])
        self.dirty.update(self.members[group])

    # -- propagation -------------------------------------------------------
    def propagate(self) -> None:
        """Turn what actuators fix and place what a placed neighbour fixes, until nothing changes.

        Sweeps the drives in order, then the links in order, and repeats while
        either did something; only drives and links whose neighbourhood changed
        are looked at (``drive_todo``, ``link_todo``), in the order a full sweep
        would meet them, so the steps are those of a full sweep.
        """
        if not self.checked:
            self.checked = True
            for d in self.drives:
                if d.kind is JointKind.R and self.group[d.base] == self.group[d.driven]:
                    raise self.fail(f"actuator {d.name!r} joins links that cannot turn relative to each other")
        changed = True
        while changed:
            changed = False
            heap = sorted(self.drive_todo)
            self.drive_todo = set()
            queued, later = set(heap), set()
            while heap:
                i = heapq.heappop(heap)
                d = self.drives[i]
                if d.kind is not JointKind.R:
                    continue
                gb, gd = self.group[d.base], self.group[d.driven]
                if (gb in self.known_groups) == (gd in self.known_groups):
                    continue
                target, source, sign = (gd, gb, 1) if gb in self.known_groups else (gb, gd, -1)
                self.mark_known(target)
                for j in self.drive_todo:  # later drives in this sweep, earlier ones in the next
                    if j <= i:
                        later.add(j)
                    elif j not in queued:
                        heapq.heappush(heap, j)
                        queued.add(j)
                self.drive_todo = set()
                self.steps.append(Turn(tuple(self.members[target]), group=target, source=source, drive=i,
                                       sign=sign, loops=self.newly_closed(), detail=f"actuator {d.name}"))
                changed = True
            self.drive_todo = later
            order = self.link_order
            links = sorted(self.link_todo, key=order.__getitem__)
            self.link_todo = set()
            heap_links = [(order[name], name) for name in links]
            queued_links, later_links = set(links), set()
            while heap_links:
                at, name = heapq.heappop(heap_links)
                if name in self.placed or self.group[name] not in self.known_groups:
                    continue
                via = self.place_via(name)
                if via is None:
                    continue
                self.mark_placed(name)
                for other in self.link_todo:  # later links in this sweep, earlier ones in the next
                    if order[other] <= at:
                        later_links.add(other)
                    elif other not in queued_links:
                        heapq.heappush(heap_links, (order[other], other))
                        queued_links.add(other)
                self.link_todo = set()
                self.steps.append(Place((name,), via, loops=self.newly_closed(), detail=f"at {via.site}"))
                changed = True
            self.link_todo = later_links

    def place_via(self, link: str) -> Via | None:
        for pin in self.m.link_pins(link):
            if self.kind[pin] is JointKind.R:
                source = self.placed_source(pin)
                if source is not None:
                    return Via(link, pin, source)
        for joint in self.p_joint.values():
            if link in joint.links and joint.name in self.drive_index:
                other = joint.links[1] if joint.links[0] == link else joint.links[0]
                if other in self.placed:
                    return Via(link, joint.name, other, 1 if joint.links[1] == link else -1, joint.axis)
        return None

    # -- the contracted graph: unplaced links and pins, placed ones merged in PLACED
    def edges(self) -> list[tuple[Edge, Node, Node]]:
        out: list[tuple[Edge, Node, Node]] = []
        for pin in self.r_pins:
            members = self.m.pin_links(pin)
            open_links = [l for l in members if l not in self.placed]
            if not open_links:
                continue
            if len(open_links) < len(members):
                out += [(PinEdge(pin, l, True), PLACED, LinkNode(l)) for l in open_links]
            else:
                out += [(PinEdge(pin, l, False), PinNode(pin), LinkNode(l)) for l in open_links]
        for joint in self.p_joint.values():
            x, y = joint.links
            if x not in self.placed and y not in self.placed:
                out.append((SlideEdge(joint.name), LinkNode(x), LinkNode(y)))
            elif (x in self.placed) != (y in self.placed):
                out.append((SlideEdge(joint.name), PLACED, LinkNode(y if x in self.placed else x)))
        return out

    def adjacency(self, edges: list[tuple[Edge, Node, Node]]) -> dict[Node, list[tuple[Edge, Node]]]:
        adjacency: dict[Node, list[tuple[Edge, Node]]] = {}
        for key, a, b in edges:
            adjacency.setdefault(a, []).append((key, b))
            adjacency.setdefault(b, []).append((key, a))
        return adjacency

    def unknowns_of(self, node: Node, key: Edge) -> set[Unknown]:
        """The unknowns entering ``node`` through edge ``key`` brings."""
        found: set[Unknown] = set()
        if isinstance(node, LinkNode) and self.group[node.link] not in self.known_groups:
            found.add(Rotation(self.group[node.link]))
        if isinstance(key, SlideEdge):
            found.add(Slide(key.joint))
            if key.joint in self.drive_index:
                found.add(DrivenSlide(key.joint))
        return found

    def small_cycle(self) -> Walk | None:
        """The shortest cycle through PLACED with one or two unknowns, or None.

        Of the shortest, the first a depth-first search from PLACED meets,
        taking the edges in the order of :meth:`edges`. A cycle stays inside
        one component of the open part of the graph, so each component's
        first shortest cycle is kept until a link in it is placed or turned
        (:meth:`mark_placed`, :meth:`mark_known`), and the one to close is the
        shortest of them, the earliest first edge breaking ties: a search of
        the whole graph would find the same one.
        """
        self.refresh_components()
        heap = self.cycle_heap  # (length, first edge's key, component), stale entries dropped here
        while heap:
            found = self.component_cycle.get(heap[0][2])
            if found is not None:
                return found[2]
            heapq.heappop(heap)
        return None

    def edge_key(self, key: Edge) -> EdgeKey:
        """Position of an edge in :meth:`edges` (the search's order)."""
        if isinstance(key, PinEdge):
            return (0, self.pin_index[key.pin], self.m.pin_links(key.pin).index(key.link))
        return (1, self.p_index[key.joint])

    def refresh_components(self) -> None:
        """Find again the components (and their first shortest cycles) that changed."""
        if not self.dirty:
            return
        seeds = set()
        for link in self.dirty:
            number = self.component.pop(link, None)
            if number is not None and number in self.component_links:
                seeds.update(self.component_links.pop(number))
                self.component_cycle.pop(number, None)
            seeds.add(link)
        self.dirty = set()
        for link in seeds:
            self.component.pop(link, None)
        for link in sorted(seeds, key=self.link_order.__getitem__):
            if link in self.placed or link in self.component:
                continue
            number = self.next_component
            self.next_component += 1
            adjacency, links = self.component_adjacency(link)
            for name in links:
                self.component[name] = number
            self.component_links[number] = links
            found = self.component_cycle[number] = self.search(adjacency)
            if found is not None:
                heapq.heappush(self.cycle_heap, (found[0], found[1], number))

    def open_edges(self, node: Node) -> list[tuple[Edge, Node]]:
        """The edges of ``node`` in the contracted graph (as :meth:`edges` has them), in their order."""
        out: list[tuple[Edge, Node]] = []
        if isinstance(node, PinNode):
            out = [(PinEdge(node.pin, l, False), LinkNode(l)) for l in self.m.pin_links(node.pin)]
        elif isinstance(node, LinkNode):
            link = node.link
            for pin in self.m.link_pins(link):
                if self.kind[pin] is not JointKind.R:
                    continue
                if self.placed_source(pin) is not None:
                    out.append((PinEdge(pin, link, True), PLACED))
                else:
                    out.append((PinEdge(pin, link, False), PinNode(pin)))
            for name in self.p_of_link.get(link, ()):
                x, y = self.p_joint[name].links
                other = y if x == link else x
                if other == link:
                    continue
                out.append((SlideEdge(name), PLACED if other in self.placed else LinkNode(other)))
        out.sort(key=lambda item: self.edge_key(item[0]))
        return out

    def component_adjacency(self, link: str) -> tuple[dict[Node, list[tuple[Edge, Node]]], list[str]]:
        """Adjacency lists of the open component holding ``link`` (and of PLACED, its edges into it)."""
        start: Node = LinkNode(link)
        adjacency: dict[Node, list[tuple[Edge, Node]]] = {}
        todo = [start]
        seen = {start}
        into_placed: list[tuple[Edge, Node]] = []
        while todo:
            node = todo.pop()
            edges = self.open_edges(node)
            adjacency[node] = edges
            for key, other in edges:
                if other is PLACED:
                    into_placed.append((key, node))
                elif other not in seen:
                    seen.add(other)
                    todo.append(other)
        if into_placed:
            into_placed.sort(key=lambda item: self.edge_key(item[0]))
            adjacency[PLACED] = into_placed
        links = [n.link for n in adjacency if isinstance(n, LinkNode)]
        return adjacency, links

    def search(self, adjacency: Mapping[Node, list[tuple[Edge, Node]]]) -> tuple[int, EdgeKey, Walk] | None:
        """The first shortest cycle through PLACED with one or two unknowns: (length, first edge's key, walk)."""
        if PLACED not in adjacency:
            return None
        best: list[Walk] = []

        def search(node: Node, path: Walk, seen: set[Node], unknowns: frozenset[Unknown]) -> None:
            if best and len(path) >= len(best[0]):
                return
            for key, other in adjacency.get(node, ()):
                if path and key == path[-1][0]:
                    continue
                if other is PLACED:
                    extra = unknowns | self.unknowns_of(PLACED, key)
                    if path and key != path[0][0] and 1 <= len(extra) <= 2 and not any(
                            isinstance(v, DrivenSlide) for v in extra):
                        cycle = path + [(key, PLACED)]
                        if not best or len(cycle) < len(best[0]):
                            best[:] = [cycle]
                    continue
                if other in seen:
                    continue
                extra = unknowns | self.unknowns_of(other, key)
                if len(extra) > 2 or len(path) >= 16:
                    continue
                search(other, path + [(key, other)], seen | {other}, extra)

        search(PLACED, [], {PLACED}, frozenset())
        if not best:
            return None
        return len(best[0]), self.edge_key(best[0][0][0]), best[0]

    # -- building a closure step -----------------------------------------
    def placed_point(self, key: Edge) -> tuple[str, tuple[float, float]]:
        """The placed link and body-frame coordinates of an edge's end in PLACED."""
        if isinstance(key, PinEdge):
            source = self.placed_source(key.pin)
            assert source is not None  # an edge into PLACED has a placed link on its pin
            return source, self.local[(source, key.pin)]
        joint = self.p_joint[key.joint]
        source = joint.links[0] if joint.links[0] in self.placed else joint.links[1]
        return source, self.local[(source, joint.name)]

    def close(self, cycles: list[Walk], links: list[str], placements: list[Via], label_links: list[str]) -> None:
        """Emit a :class:`Close` step for the cyclic walks ``cycles``."""
        groups: list[str] = []
        slides: list[str] = []

        def group_index(link: str) -> int:
            g = self.group[link]
            if g not in groups:
                groups.append(g)
            return groups.index(g)

        def slide_index(joint: str) -> int:
            if joint not in slides:
                slides.append(joint)
            return slides.index(joint)

        offsets: list[tuple[str, tuple[PlacedPoint | TurnedSegment, ...]]] = []
        directions: dict[str, SlideDirection] = {}
        out_cycles = []
        depends_links: set[str] = set()
        depends_groups: set[str] = set()
        for number, walk in enumerate(cycles):
            terms: list[Term] = []
            known: list[PlacedPoint | TurnedSegment] = []
            count = len(walk)
            for i, (key_in, node) in enumerate(walk):
                key_out, entering = walk[(i + 1) % count]
                if node is PLACED:
                    for sign, key in ((1, key_out), (-1, key_in)):
                        source, xy = self.placed_point(key)
                        known.append(PlacedPoint(source, xy, sign))
                        depends_links.add(source)
                elif isinstance(node, LinkNode):
                    link = node.link
                    a = self.local[(link, key_in.site)]
                    b = self.local[(link, key_out.site)]
                    seg = (b[0] - a[0], b[1] - a[1])
                    if seg != (0.0, 0.0):
                        if self.group[link] in self.known_groups:
                            known.append(TurnedSegment(self.group[link], seg))
                            depends_groups.add(self.group[link])
                        else:
                            terms.append(Term(seg, angle=group_index(link)))
                # crossing the edge into the next node
                if isinstance(key_out, SlideEdge):
                    joint = self.p_joint[key_out.joint]
                    assert joint.axis is not None  # every P pair has one (the loader checks)
                    entering_link = (entering.link if isinstance(entering, LinkNode)
                                     else self.placed_point(key_out)[0])
                    sign = 1 if joint.links[1] == entering_link else -1
                    g = self.group[joint.links[0]]
                    index = slide_index(joint.name)
                    if g in self.known_groups:
                        name = f"w:{joint.name}"
                        directions[name] = SlideDirection(name, g, joint.axis)
                        depends_groups.add(g)
                        terms.append(Term(None, slide=index, direction=name, sign=sign))
                    else:
                        terms.append(Term(joint.axis, angle=group_index(joint.links[0]), slide=index, sign=sign))
            offset = None
            if known:
                offset = f"c{number}"
                offsets.append((offset, tuple(known)))
            out_cycles.append(Cycle(tuple(terms), offset))
        for link in links:  # a link on no cycle (a dangling crank) still has its rotation to find
            if self.group[link] not in self.known_groups:
                group_index(link)
        relations, relation_values = [], []
        group_set = set(groups)
        # only the drives of these groups and slides can relate them (in the drives' order)
        near = {i for g in groups for i in self.drives_of_group.get(g, ())}
        near.update(self.drive_index[name] for name in slides if name in self.drive_index)
        for i in sorted(near):
            d = self.drives[i]
            if d.kind is JointKind.R and self.group[d.driven] in group_set and self.group[d.base] in group_set:
                relations.append(Relation("angle", groups.index(self.group[d.driven]),
                                          groups.index(self.group[d.base]), f"r:{d.name}"))
                relation_values.append(RelationValue(f"r:{d.name}", "angle", i))
            elif d.kind is JointKind.P and d.name in slides:
                relations.append(Relation("slide", slides.index(d.name), None, f"r:{d.name}"))
                relation_values.append(RelationValue(f"r:{d.name}", "slide", i))
        reference = reference_parameters(offsets, directions.values(), relation_values)
        for link in links:
            self.mark_placed(link)
        for g in groups:
            if g not in self.known_groups:
                self.mark_known(g)
        closed = self.newly_closed()
        label = "+".join(closed) if closed else "+".join(label_links)
        problem = LoopProblem(tuple(groups), tuple(slides), tuple(out_cycles), tuple(relations), reference, label)
        if problem.equations < problem.unknowns or not out_cycles:  # no cycle: a dangling crank or slider
            free = ", ".join(links)
            why = (f"{problem.unknowns} unknowns, {problem.equations} equations" if out_cycles
                   else "no loop holds them")
            raise self.fail(f"the actuators leave links {free} free to move ({why}): add actuators or "
                            "choose other ones")
        solver = solver_registry.choose(problem, self.preference)
        if solver is None:
            if self.preference == "auto":
                raise RuntimeError(f"no solver supports the closure of {label}")  # newton supports any
            raise UsageError(f"solver {self.preference!r} cannot close {label} "
                             f"({problem.unknowns} unknowns in {len(problem.cycles)} cycles); try 'auto'")
        if solver.singular_reference(problem, self.scale):
            self.warnings.append(f"loop {label} is drawn at a singular pose (its links are collinear): the "
                                 "assembly mode to keep is ambiguous, +1 taken")
        pins = sorted({key.site for walk in cycles for key, _ in walk}, key=lambda p: self.pin_index.get(p, 0))
        self.steps.append(Close(
            tuple(links), solver=solver.name, problem=problem, loops=closed,
            detail=f"links {' '.join(links)} through {' '.join(pins)}", via=tuple(placements),
            offsets=tuple(offsets), directions=tuple(directions.values()), relations=tuple(relation_values),
            slides=tuple(slides), depends_links=tuple(sorted(depends_links)),
            depends_groups=tuple(sorted(depends_groups))))

    def close_cycle(self, cycle: Walk) -> None:
        """A dyad (or rigid) closure along one small cycle from PLACED."""
        # cycle: [(edge entering node, node), ...] from PLACED, the last entering PLACED again
        walk: Walk = [(cycle[-1][0], PLACED)] + cycle[:-1]
        links = [n.link for _, n in cycle[:-1] if isinstance(n, LinkNode)]
        # place from both ends toward the middle, where the closure error then sits
        half = (len(links) + 1) // 2
        forward = self.chain_vias(cycle, links[:half])
        backward = self.chain_vias(self.reverse(cycle), links[half:][::-1])
        self.close([walk], links, forward + backward, links)

    @staticmethod
    def reverse(cycle: Walk) -> Walk:
        keys = [k for k, _ in cycle]
        nodes: list[Node] = [PLACED] + [n for _, n in cycle[:-1]]
        return list(zip(keys[::-1], nodes[1:][::-1] + [PLACED], strict=True))

    def chain_vias(self, cycle: Walk, links: list[str]) -> list[Via]:
        """Placements along ``cycle`` from PLACED for the first ``links`` of it."""
        vias = []
        previous: Node = PLACED
        want = list(links)
        for key, node in cycle:
            if not want:
                break
            if not isinstance(node, LinkNode):
                continue
            if node.link != want[0]:
                break
            vias.append(self.via_from(previous, key, node.link))
            previous = node
            want.pop(0)
        return vias

    def via_from(self, previous: Node, key: Edge, link: str) -> Via:
        """Place ``link`` from ``previous`` (PLACED or a link) through edge ``key`` (or the pin it ends in)."""
        if isinstance(key, SlideEdge):
            joint = self.p_joint[key.joint]
            other = joint.links[0] if joint.links[1] == link else joint.links[1]
            return Via(link, joint.name, other, 1 if joint.links[1] == link else -1, joint.axis)
        if isinstance(previous, LinkNode):
            return Via(link, key.pin, previous.link)
        source = self.placed_source(key.pin)
        assert source is not None  # a pin edge into PLACED has a placed link
        return Via(link, key.pin, source)

    # -- coupled remainder ---------------------------------------------------
    def close_component(self) -> None:
        edges = self.edges()
        adjacency = self.adjacency(edges)
        unplaced = [l.name for l in self.m.links if l.name not in self.placed]
        # components of the unplaced part, joined also by actuators between unknown rotations
        start: Node = LinkNode(unplaced[0])
        component, todo = {start}, [start]
        while todo:
            node = todo.pop()
            neighbours = [b for _, b in adjacency.get(node, ()) if b is not PLACED]
            if isinstance(node, LinkNode):
                for d in self.drives:
                    if node.link in (d.base, d.driven):
                        partner = d.driven if node.link == d.base else d.base
                        if partner not in self.placed:
                            neighbours.append(LinkNode(partner))
            for nb in neighbours:
                if nb not in component:
                    component.add(nb)
                    todo.append(nb)
        links = [n for n in unplaced if LinkNode(n) in component]
        # spanning tree from PLACED, then one cycle per edge off the tree
        tree_parent: dict[Node, tuple[Node | None, Edge | None]] = {PLACED: (None, None)}
        order: list[Node] = [PLACED]
        queue: list[Node] = [PLACED]
        while queue:
            node = queue.pop(0)
            for key, other in adjacency.get(node, ()):
                if other is not PLACED and other not in component:
                    continue
                if other in tree_parent:
                    continue
                tree_parent[other] = (node, key)
                order.append(other)
                queue.append(other)
        tree_keys = {v[1] for v in tree_parent.values() if v[1] is not None}
        cycles = []
        for key, a, b in edges:
            if key in tree_keys:
                continue
            if not all(n is PLACED or n in component for n in (a, b)):
                continue
            cycles.append(self.fundamental(tree_parent, key, a, b))
        placements = []
        for node in order[1:]:
            if not isinstance(node, LinkNode):
                continue
            parent, edge = tree_parent[node]
            assert parent is not None and edge is not None
            if isinstance(parent, PinNode):  # through a pin node: from the link above that pin
                parent = tree_parent[parent][0]
                assert parent is not None
            placements.append(self.via_from(parent, edge, node.link))
        self.close(cycles, links, placements, links)

    @staticmethod
    def fundamental(parent: Mapping[Node, tuple[Node | None, Edge | None]], key: Edge, a: Node, b: Node) -> Walk:
        """The cycle of off-tree edge ``key`` (a-b): tree path a..b plus the edge, as a cyclic walk."""
        def up(node: Node) -> list[Node]:
            chain = [node]
            while True:
                above = parent[node][0]
                if above is None:
                    return chain
                node = above
                chain.append(node)

        def edge_above(node: Node) -> Edge:
            edge = parent[node][1]
            assert edge is not None
            return edge

        pa, pb = up(a), up(b)
        common = next(n for n in pa if n in pb)
        down = pa[:pa.index(common) + 1][::-1]      # common ... a
        rise = pb[:pb.index(common)]                 # b ... the child of common
        nodes = down + rise
        between = [edge_above(down[i + 1]) for i in range(len(down) - 1)] + [key]
        between += [edge_above(node) for node in rise]  # each up to its parent
        # walk[i] = (edge entering nodes[i], nodes[i]); between[i] runs nodes[i] -> nodes[i + 1]
        return [(between[i - 1], nodes[i]) for i in range(len(nodes))]

    def run(self) -> Planner:
        """Plan every link; returns ``self`` with :attr:`steps` and :attr:`warnings` filled."""
        self.propagate()
        while len(self.placed) < len(self.m.links):
            cycle = self.small_cycle()
            if cycle is not None:
                self.close_cycle(cycle)
            else:
                self.close_component()
            self.propagate()
        for loop in self.loops:
            if loop.id not in self.closed:  # pragma: no cover - every loop's links end up placed
                raise RuntimeError(f"loop {loop.id} was never closed")
        return self


def reference_parameters(offsets: list[tuple[str, tuple[PlacedPoint | TurnedSegment, ...]]],
                         directions: Iterable[SlideDirection],
                         relation_values: list[RelationValue]) -> dict[str, Vector | float]:
    """Parameter values in the reference pose: every rotation 0, every translation 0."""
    ref: dict[str, Vector | float] = {}
    for name, parts in offsets:
        x = y = 0.0
        for part in parts:
            vec = part.xy if isinstance(part, PlacedPoint) else part.vector
            x, y = x + part.sign * vec[0], y + part.sign * vec[1]
        ref[name] = (x, y)
    for direction in directions:
        ref[direction.name] = direction.axis
    for value in relation_values:
        ref[value.name] = 0.0
    return ref
