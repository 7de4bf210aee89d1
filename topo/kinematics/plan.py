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

from collections.abc import Iterable, Mapping

import solvers as solver_registry
from solvers.base import Cycle, LoopProblem, Relation, Term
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

    # -- helpers -----------------------------------------------------------
    def fail(self, message: str) -> MechanismFileError:
        path = f"actuators.{self.m.actuators[0].joint}" if self.m.actuators else ""
        line, col = self.m.location(path)
        return MechanismFileError([Problem(self.m.source, line, col, message)])

    def placed_source(self, pin: str) -> str | None:
        return next((l for l in self.m.pin_links(pin) if l in self.placed), None)

    def newly_closed(self) -> tuple[str, ...]:
        done = tuple(l.id for l in self.loops if l.id not in self.closed and all(x in self.placed for x in l.links))
        self.closed.update(done)
        return done

    # -- propagation -------------------------------------------------------
    def propagate(self) -> None:
        changed = True
        while changed:
            changed = False
            for i, d in enumerate(self.drives):
                if d.kind is not JointKind.R:
                    continue
                gb, gd = self.group[d.base], self.group[d.driven]
                if gb == gd:
                    raise self.fail(f"actuator {d.name!r} joins links that cannot turn relative to each other")
                if (gb in self.known_groups) == (gd in self.known_groups):
                    continue
                target, source, sign = (gd, gb, 1) if gb in self.known_groups else (gb, gd, -1)
                self.known_groups.add(target)
                self.steps.append(Turn(tuple(l for l, g in self.group.items() if g == target), group=target,
                                       source=source, drive=i, sign=sign, loops=self.newly_closed(),
                                       detail=f"actuator {d.name}"))
                changed = True
            for link in self.m.links:
                name = link.name
                if name in self.placed or self.group[name] not in self.known_groups:
                    continue
                via = self.place_via(name)
                if via is not None:
                    self.placed.add(name)
                    self.steps.append(Place((name,), via, loops=self.newly_closed(), detail=f"at {via.site}"))
                    changed = True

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
        """The shortest cycle through PLACED with one or two unknowns, or None."""
        adjacency = self.adjacency(self.edges())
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
        return best[0] if best else None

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
        for i, d in enumerate(self.drives):
            if d.kind is JointKind.R and self.group[d.driven] in group_set and self.group[d.base] in group_set:
                relations.append(Relation("angle", groups.index(self.group[d.driven]),
                                          groups.index(self.group[d.base]), f"r:{d.name}"))
                relation_values.append(RelationValue(f"r:{d.name}", "angle", i))
            elif d.kind is JointKind.P and d.name in slides:
                relations.append(Relation("slide", slides.index(d.name), None, f"r:{d.name}"))
                relation_values.append(RelationValue(f"r:{d.name}", "slide", i))
        reference = reference_parameters(offsets, directions.values(), relation_values)
        for link in links:
            self.placed.add(link)
        self.known_groups.update(groups)
        closed = self.newly_closed()
        label = "+".join(closed) if closed else "+".join(label_links)
        problem = LoopProblem(tuple(groups), tuple(slides), tuple(out_cycles), tuple(relations), reference, label)
        if problem.equations < problem.unknowns:
            free = ", ".join(links)
            raise self.fail(f"the actuators leave links {free} free to move ({problem.unknowns} unknowns, "
                            f"{problem.equations} equations): add actuators or choose other ones")
        solver = solver_registry.choose(problem, self.preference)
        if solver is None:
            if self.preference == "auto":
                raise RuntimeError(f"no solver supports the closure of {label}")  # newton supports any
            raise UsageError(f"solver {self.preference!r} cannot close {label} "
                             f"({problem.unknowns} unknowns in {len(problem.cycles)} cycles); try 'auto'")
        singular = getattr(solver, "singular_reference", None)
        if singular is not None and singular(problem, self.scale):
            self.warnings.append(f"loop {label} is drawn at a singular pose (its links are collinear): the "
                                 "assembly mode to keep is ambiguous, +1 taken")
        pins = sorted({key.site for walk in cycles for key, _ in walk},
                      key=lambda p: self.m.pins.index(p) if p in self.m.pins else 0)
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
                        other = d.driven if node.link == d.base else d.base
                        if other not in self.placed:
                            neighbours.append(LinkNode(other))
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
                         relation_values: list[RelationValue]) -> dict[str, object]:
    """Parameter values in the reference pose: every rotation 0, every translation 0."""
    ref: dict[str, object] = {}
    for name, parts in offsets:
        x = y = 0.0
        for part in parts:
            vec = part.xy if isinstance(part, PlacedPoint) else part.vector
            x, y = x + part.sign * vec[0], y + part.sign * vec[1]
        ref[name] = (x, y)
    for direction in directions:
        ref[direction.name] = tuple(direction.axis)
    for value in relation_values:
        ref[value.name] = 0.0
    return ref
