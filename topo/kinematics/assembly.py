"""Assembly: solving every joint of a mechanism for given actuator values.

A mechanism is assembled link by link from the ground. Each link has a
rotation and a translation from its reference pose (its body frame is the
world frame there). The **plan**, built once per mechanism, orders the work:

1. **actuators**: an R actuator fixes the rotation of its driven link
   relative to its base (``θ_driven - θ_base = v - v_ref``), a P actuator the
   slide; links joined by a P pair turn together;
2. **placement**: a link whose rotation is known and that shares a pin with a
   placed link is placed;
3. **dyads**: a cycle through placed links with only two unknowns left (two
   rotations, or a rotation and a slide) is closed in closed form
   (:mod:`solvers.dyad`): the lizard's four five-bars one by one, a Watt or
   Stephenson six-bar's loops one after another;
4. **coupled loops**: what remains (a 3-RRR platform, a Stephenson III
   driven at its far link) is closed as one problem by the Newton solver
   (:mod:`solvers.newton`), and the steps repeat.

Each closure is a :class:`solvers.base.LoopProblem`; the plan records which
solver closes it (``auto``: analytic before numeric) and which of the
mechanism's loops (:func:`topo.loops.find_loops`) it closes. Every closure
keeps the assembly mode of the reference pose. Values are arrays that
broadcast, so a grid of inputs keeps its axes through the work: a loop
driven by two of four actuators is solved on their two-dimensional grid only.

A link ``length:`` override is honoured when the file is loaded
(:func:`apply_lengths`): the reference pose is assembled with the new
lengths at the drawn actuator values and modes, and becomes the reference.

Examples
--------
>>> from topo.loader import load
>>> plan = assembly_plan(load("five-bar"))
>>> plan.actuators, plan.solvers
(('A', 'E'), {'L1': 'dyad-rrr'})
>>> sol = plan.solve({"A": [110.0, 150.0, 160.0], "E": [70.0, 84.974928, 0.0]})
>>> sol.reachable.tolist()
[True, True, False]
>>> [round(float(v), 6) for v in sol.joints["C"][1]]
[1.192885, 1.666897]
>>> round(float(sol.gap["L1"][2]), 6)     # seed-math case C9: 1.909 from closing
1.909022
"""

from __future__ import annotations

import math
from collections import OrderedDict
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

import solvers as solver_registry
from solvers.base import Cycle, LoopProblem, Relation, Status, Term
from topo.errors import MechanismFileError, Problem, UnreachableError, UsageError
from topo.kinematics.actuation import Drive, check_values, default_actuator, drives
from topo.loops import Loop, find_loops
from topo.model import JointKind, Mechanism

__all__ = ["AssemblyPlan", "Solution", "Step", "assembly_plan", "solve_pose", "apply_lengths",
           "reference_solution", "format_pose"]

#: Loops that close (or are placed) only up to the drawing's own rounding count
#: as closed below this residual, times the mechanism's size.
RESIDUAL_TOLERANCE = 1e-6


# --------------------------------------------------------------------------
# geometry
# --------------------------------------------------------------------------
def _scale(mechanism: Mechanism) -> float:
    """Diagonal of the bounding box of every joint and point in the reference pose."""
    xy = [j.at for j in mechanism.joints] + [p.at for p in mechanism.points]
    if not xy:
        return 1.0
    arr = np.array(xy, dtype=float)
    size = float(np.hypot(*(arr.max(axis=0) - arr.min(axis=0))))
    return size if size > 0 else 1.0


def _geometry(mechanism: Mechanism, lengths: bool) -> dict[tuple[str, str], tuple[float, float]]:
    """Body-frame coordinates of every site (pin, P pair, point) on every link.

    The body frame is the world frame of the reference pose, so a site's
    coordinates are its ``at``; with ``lengths`` a binary link with a
    ``length:`` keeps its first pin and moves its second along the link.
    """
    local: dict[tuple[str, str], tuple[float, float]] = {}
    for joint in mechanism.joints:
        for link in joint.links:
            local[(link, joint.pin)] = joint.at
    for point in mechanism.points:
        local[(point.link, point.name)] = point.at
    if lengths:
        for link in mechanism.links:
            if link.length is None:
                continue
            first, second = mechanism.link_pins(link.name)[:2]
            (ax, ay), (bx, by) = local[(link.name, first)], local[(link.name, second)]
            drawn = math.hypot(bx - ax, by - ay)
            if drawn == 0:
                continue
            k = link.length / drawn
            local[(link.name, second)] = (ax + k * (bx - ax), ay + k * (by - ay))
    return local


# --------------------------------------------------------------------------
# steps of a plan
# --------------------------------------------------------------------------
@dataclass(frozen=True, slots=True)
class _Via:
    """How a link is placed from a neighbour: through a shared pin, or along a P pair."""

    link: str
    site: str                 # pin or P pair name
    source: str               # the placed neighbour link
    slide_sign: int = 0       # P: world_link(site) = world_source(site) + sign s R u
    axis: tuple[float, float] | None = None


@dataclass(frozen=True, slots=True)
class Step:
    """One step of an assembly plan.

    Attributes
    ----------
    kind : str
        ``"turn"`` (an actuator sets a rotation), ``"place"`` (a link placed
        from a neighbour) or ``"close"`` (a loop problem solved).
    links : tuple of str
        Links whose rotation or position the step fixes.
    solver : str
        For ``close``: the solver's name.
    loops : tuple of str
        Ids of the mechanism's loops that are complete after this step.
    problem : LoopProblem or None
    detail : str
        For people: the actuator, the pin, or the joints of the closure.
    """

    kind: str
    links: tuple[str, ...]
    solver: str = ""
    loops: tuple[str, ...] = ()
    problem: LoopProblem | None = None
    detail: str = ""
    # evaluation data (private)
    group: str = ""
    source: str = ""
    drive: int = -1
    sign: int = 1
    via: tuple[_Via, ...] = ()
    offsets: tuple[tuple[str, tuple], ...] = ()
    directions: tuple[tuple[str, str, tuple[float, float]], ...] = ()
    relation_values: tuple[tuple[str, str, int, int], ...] = ()
    slide_names: tuple[str, ...] = ()
    depends_links: tuple[str, ...] = ()
    depends_groups: tuple[str, ...] = ()


class _Plan:
    """Builds the steps (the planning state: known rotations, placed links)."""

    def __init__(self, mechanism: Mechanism, drive_list: tuple[Drive, ...], local, loops: tuple[Loop, ...],
                 scale: float, preference: str):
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

        def root(x):
            while parent[x] != x:
                x = parent[x]
            return x

        order = {link.name: i for i, link in enumerate(mechanism.links)}
        for joint in self.p_joint.values():
            a, b = sorted((root(joint.links[0]), root(joint.links[1])), key=order.__getitem__)
            parent[b] = a
        ground_root = root(mechanism.ground)
        self.group = {name: root(name) for name in parent}
        # the ground's group has the ground's (null) rotation: name it after the ground
        self.group = {k: (mechanism.ground if v == ground_root else v) for k, v in self.group.items()}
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
                self.steps.append(Step("turn", tuple(l for l, g in self.group.items() if g == target),
                                       detail=f"actuator {d.name}", group=target, source=source, drive=i,
                                       sign=sign, loops=self.newly_closed()))
                changed = True
            for link in self.m.links:
                name = link.name
                if name in self.placed or self.group[name] not in self.known_groups:
                    continue
                via = self.place_via(name)
                if via is not None:
                    self.placed.add(name)
                    self.steps.append(Step("place", (name,), detail=f"at {via.site}", via=(via,),
                                           loops=self.newly_closed()))
                    changed = True

    def place_via(self, link: str) -> _Via | None:
        for pin in self.m.link_pins(link):
            if self.kind[pin] is JointKind.R:
                source = self.placed_source(pin)
                if source is not None:
                    return _Via(link, pin, source)
        for joint in self.p_joint.values():
            if link in joint.links and joint.name in self.drive_index:
                other = joint.links[1] if joint.links[0] == link else joint.links[0]
                if other in self.placed:
                    return _Via(link, joint.name, other, 1 if joint.links[1] == link else -1, joint.axis)
        return None

    # -- the contracted graph: unplaced links and pins, placed ones merged in K
    def edges(self) -> list[tuple[tuple, Any, Any]]:
        out = []
        for pin in self.r_pins:
            members = self.m.pin_links(pin)
            open_links = [l for l in members if l not in self.placed]
            if not open_links:
                continue
            if len(open_links) < len(members):
                out += [(("at", pin, l), "K", ("L", l)) for l in open_links]
            else:
                out += [(("inc", pin, l), ("J", pin), ("L", l)) for l in open_links]
        for joint in self.p_joint.values():
            x, y = joint.links
            if x not in self.placed and y not in self.placed:
                out.append((("P", joint.name), ("L", x), ("L", y)))
            elif (x in self.placed) != (y in self.placed):
                out.append((("P", joint.name), "K", ("L", y if x in self.placed else x)))
        return out

    def variables_of(self, node, key) -> set:
        found = set()
        if node != "K" and node[0] == "L" and self.group[node[1]] not in self.known_groups:
            found.add(("g", self.group[node[1]]))
        if key[0] == "P":
            joint = self.p_joint[key[1]]
            found.add(("s", joint.name))
            if joint.name in self.drive_index:
                found.add(("relation", joint.name))  # driven slide with unknown rotation: not a dyad
        return found

    def small_cycle(self):
        """The shortest cycle through K with one or two unknowns, or None."""
        adjacency: dict[Any, list] = {}
        for key, a, b in self.edges():
            adjacency.setdefault(a, []).append((key, b))
            adjacency.setdefault(b, []).append((key, a))
        if "K" not in adjacency:
            return None
        best: list = []

        def search(node, path, seen, unknowns):
            if best and len(path) >= len(best[0][0]):
                return
            for key, other in adjacency.get(node, ()):
                if path and key == path[-1][0]:
                    continue
                if other == "K":
                    extra = unknowns | self.variables_of("K", key)
                    if path and key != path[0][0] and 1 <= len(extra) <= 2 and not any(v[0] == "relation"
                                                                                      for v in extra):
                        cycle = path + [(key, "K")]
                        if not best or len(cycle) < len(best[0][0]):
                            best[:] = [(cycle, extra)]
                    continue
                if other in seen:
                    continue
                extra = unknowns | self.variables_of(other, key)
                if len(extra) > 2 or len(path) >= 16:
                    continue
                search(other, path + [(key, other)], seen | {other}, extra)

        search("K", [], {"K"}, frozenset())
        return best[0][0] if best else None

    # -- building a closure step -----------------------------------------
    def site(self, key) -> str:
        return key[1]

    def k_point(self, key) -> tuple[str, tuple[float, float]]:
        """The placed link and body-frame coordinates of an edge's end in K."""
        if key[0] == "at":
            source = self.placed_source(key[1])
            return source, self.local[(source, key[1])]
        joint = self.p_joint[key[1]]
        source = joint.links[0] if joint.links[0] in self.placed else joint.links[1]
        return source, self.local[(source, joint.name)]

    def close(self, cycles: list[list], links: list[str], placements: list[_Via], label_links) -> None:
        """Emit a ``close`` step for walks ``cycles`` ([(edge key, node), ...], cyclic)."""
        groups: list[str] = []
        slides: list[str] = []

        def group_index(link):
            g = self.group[link]
            if g not in groups:
                groups.append(g)
            return groups.index(g)

        def slide_index(joint):
            if joint not in slides:
                slides.append(joint)
            return slides.index(joint)

        offsets, directions, out_cycles = [], {}, []
        depends_links, depends_groups = set(), set()
        for number, walk in enumerate(cycles):
            terms: list[Term] = []
            known: list[tuple] = []
            count = len(walk)
            for i, (key_in, node) in enumerate(walk):
                key_out = walk[(i + 1) % count][0]
                if node == "K":
                    for sign, key in ((1, key_out), (-1, key_in)):
                        source, xy = self.k_point(key)
                        known.append(("point", source, xy, sign))
                        depends_links.add(source)
                elif node[0] == "L":
                    link = node[1]
                    a = self.local[(link, self.site(key_in))]
                    b = self.local[(link, self.site(key_out))]
                    seg = (b[0] - a[0], b[1] - a[1])
                    if seg != (0.0, 0.0):
                        if self.group[link] in self.known_groups:
                            known.append(("turned", self.group[link], seg, 1))
                            depends_groups.add(self.group[link])
                        else:
                            terms.append(Term(seg, angle=group_index(link)))
                # crossing the edge into the next node
                nxt = walk[(i + 1) % count]
                if key_out[0] == "P":
                    joint = self.p_joint[key_out[1]]
                    entering = nxt[1]
                    entering_link = entering[1] if entering != "K" else self.k_point(key_out)[0]
                    sign = 1 if joint.links[1] == entering_link else -1
                    g = self.group[joint.links[0]]
                    index = slide_index(joint.name)
                    if g in self.known_groups:
                        directions[f"w:{joint.name}"] = (g, joint.axis)
                        depends_groups.add(g)
                        terms.append(Term(None, slide=index, direction=f"w:{joint.name}", sign=sign))
                    else:
                        terms.append(Term(joint.axis, angle=group_index(joint.links[0]), slide=index, sign=sign))
            offset = None
            if known:
                offset = f"c{number}"
                offsets.append((offset, tuple(known)))
            out_cycles.append(Cycle(tuple(terms), offset))
        relations, relation_values = [], []
        group_set = set(groups)
        for i, d in enumerate(self.drives):
            if d.kind is JointKind.R and self.group[d.driven] in group_set and self.group[d.base] in group_set:
                relations.append(Relation("angle", groups.index(self.group[d.driven]),
                                          groups.index(self.group[d.base]), f"r:{d.name}"))
                relation_values.append((f"r:{d.name}", "angle", i, 1))
            elif d.kind is JointKind.P and d.name in slides:
                relations.append(Relation("slide", slides.index(d.name), None, f"r:{d.name}"))
                relation_values.append((f"r:{d.name}", "slide", i, 1))
        reference = self.reference_params(offsets, directions, relation_values)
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
        pins = sorted({key[1] for walk in cycles for key, _ in walk},
                      key=lambda p: self.m.pins.index(p) if p in self.m.pins else 0)
        self.steps.append(Step(
            "close", tuple(links), solver=solver.name, loops=closed, problem=problem,
            detail=f"links {' '.join(links)} through {' '.join(pins)}", via=tuple(placements),
            offsets=tuple(offsets), directions=tuple((k, g, a) for k, (g, a) in directions.items()),
            relation_values=tuple(relation_values), slide_names=tuple(slides),
            depends_links=tuple(sorted(depends_links)), depends_groups=tuple(sorted(depends_groups))))

    def reference_params(self, offsets, directions, relation_values) -> dict:
        """Parameter values in the reference pose: every rotation 0, every translation 0."""
        ref: dict[str, Any] = {}
        for name, parts in offsets:
            x = y = 0.0
            for kind, _, vec, sign, *rest in parts:
                if kind in ("point", "turned"):
                    x, y = x + sign * vec[0], y + sign * vec[1]
            ref[name] = (x, y)
        for name, (_, axis) in directions.items():
            ref[name] = tuple(axis)
        for name, *_ in relation_values:
            ref[name] = 0.0
        return ref

    def close_cycle(self, cycle) -> None:
        """A dyad (or rigid) closure along one small cycle from K."""
        # cycle: [(edge entering node, node), ...] from K, the last entering K again
        walk = [(cycle[-1][0], "K")] + cycle[:-1]
        links = [n[1] for _, n in cycle[:-1] if n[0] == "L"]
        # place from both ends toward the middle, where the closure error then sits
        half = (len(links) + 1) // 2
        forward = self.chain_vias(cycle, links[:half])
        backward = self.chain_vias(self.reverse(cycle), links[half:][::-1])
        placements = forward + backward
        self.close([walk], links, placements, links)

    def reverse(self, cycle):
        keys = [k for k, _ in cycle]
        nodes = ["K"] + [n for _, n in cycle[:-1]]
        rev_keys = keys[::-1]
        rev_nodes = nodes[1:][::-1] + ["K"]
        return list(zip(rev_keys, rev_nodes))

    def chain_vias(self, cycle, links) -> list[_Via]:
        """Placements along ``cycle`` from K for the first ``links`` of it."""
        vias = []
        previous = "K"
        want = list(links)
        for key, node in cycle:
            if not want:
                break
            if node == "K" or node[0] != "L":
                continue
            link = node[1]
            if link != want[0]:
                break
            vias.append(self.via_from(previous, key, link))
            previous = link
            want.pop(0)
        return vias

    def via_from(self, previous, key, link) -> _Via:
        """Place ``link`` from ``previous`` (K or a link) through edge ``key`` (or the pin it ends in)."""
        if key[0] == "P":
            joint = self.p_joint[key[1]]
            other = joint.links[0] if joint.links[1] == link else joint.links[1]
            return _Via(link, joint.name, other, 1 if joint.links[1] == link else -1, joint.axis)
        pin = key[1]
        source = self.placed_source(pin) if previous == "K" else previous
        return _Via(link, pin, source)

    # -- coupled remainder ---------------------------------------------------
    def close_component(self) -> None:
        edges = self.edges()
        adjacency: dict[Any, list] = {}
        for key, a, b in edges:
            adjacency.setdefault(a, []).append((key, b))
            adjacency.setdefault(b, []).append((key, a))
        unplaced = [l.name for l in self.m.links if l.name not in self.placed]
        # components of the unplaced part, joined also by actuators between unknown rotations
        links_of_group: dict[str, list[str]] = {}
        for name in unplaced:
            links_of_group.setdefault(self.group[name], []).append(name)
        start = ("L", unplaced[0])
        component, todo = {start}, [start]
        while todo:
            node = todo.pop()
            neighbours = [b for _, b in adjacency.get(node, ()) if b != "K"]
            if node[0] == "L":
                for d in self.drives:
                    if node[1] in (d.base, d.driven):
                        other = d.driven if node[1] == d.base else d.base
                        if other not in self.placed:
                            neighbours.append(("L", other))
            for nb in neighbours:
                if nb not in component:
                    component.add(nb)
                    todo.append(nb)
        links = [n for n in unplaced if ("L", n) in component]
        # spanning tree from K, then one cycle per edge off the tree
        tree_parent: dict[Any, tuple] = {"K": (None, None)}
        order = ["K"]
        queue = ["K"]
        used = set()
        while queue:
            node = queue.pop(0)
            for key, other in adjacency.get(node, ()):
                if other != "K" and other not in component:
                    continue
                if other in tree_parent:
                    continue
                tree_parent[other] = (node, key)
                used.add((key, node, other))
                order.append(other)
                queue.append(other)
        tree_keys = {v[1] for v in tree_parent.values() if v[1] is not None}
        cycles = []
        for key, a, b in edges:
            if key in tree_keys:
                continue
            if not all(n == "K" or n in component for n in (a, b)):
                continue
            cycles.append(self.fundamental(tree_parent, key, a, b))
        placements = []
        for node in order[1:]:
            if node[0] != "L":
                continue
            parent, key = tree_parent[node]
            if parent == "K" or parent[0] == "L":
                placements.append(self.via_from(parent if parent == "K" else parent[1], key, node[1]))
            else:  # through a pin node: from the link above that pin
                grand, _ = tree_parent[parent]
                placements.append(self.via_from(grand if grand == "K" else grand[1], key, node[1]))
        self.close(cycles, links, placements, links)

    def fundamental(self, parent, key, a, b):
        """The cycle of off-tree edge ``key`` (a-b): tree path a..b plus the edge, as a cyclic walk."""
        def up(node):
            chain = [node]
            while parent[node][0] is not None:
                node = parent[node][0]
                chain.append(node)
            return chain

        pa, pb = up(a), up(b)
        common = next(n for n in pa if n in pb)
        down = pa[:pa.index(common) + 1][::-1]      # common ... a
        rise = pb[:pb.index(common)]                 # b ... the child of common
        nodes = down + rise
        between = [parent[down[i + 1]][1] for i in range(len(down) - 1)] + [key]
        between += [parent[node][1] for node in rise]  # each up to its parent
        # walk[i] = (edge entering nodes[i], nodes[i]); between[i] runs nodes[i] -> nodes[i + 1]
        return [(between[i - 1], nodes[i]) for i in range(len(nodes))]

    def run(self) -> None:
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


# --------------------------------------------------------------------------
# evaluation
# --------------------------------------------------------------------------
class _State:
    """Rotations, translations and validity while a plan runs (arrays broadcast)."""

    __slots__ = ("rot", "anchor", "valid_rot", "valid_pos", "values", "turn", "slide", "loops")

    def __init__(self, ground: str):
        self.rot: dict[str, tuple] = {ground: (1.0, 0.0)}
        # a link's pose as a body point and where it is: world(p) = R (p - body) + at, so the pin a
        # link was placed through costs nothing to report
        self.anchor: dict[str, tuple] = {ground: ((0.0, 0.0), (0.0, 0.0))}
        self.valid_rot: dict[str, Any] = {ground: True}
        self.valid_pos: dict[str, Any] = {ground: True}
        self.values: list = []
        self.turn: list = []
        self.slide: dict[str, Any] = {}
        self.loops: dict[str, tuple] = {}


@dataclass(frozen=True, slots=True)
class Solution:
    """Positions of a mechanism for ``S`` samples of actuator values.

    Attributes
    ----------
    inputs : dict of str to ndarray (S,)
        Actuator values (degrees for R, length units for P).
    joints : dict of str to ndarray (S, 2)
        Every pin once (a pin through k links under its own name), and every
        P pair (the slider's point). Rows that are not ``reachable`` hold
        the reference position: never NaN.
    points : dict of str to ndarray (S, 2)
    angles : dict of str to ndarray (S,)
        Rotation of each link's body frame from the reference pose, radians.
    reachable : ndarray of bool (S,)
        Every loop closed, in the reference assembly mode.
    loop_reachable : dict of str to ndarray of bool (S,)
        Per loop: it and every loop it builds on closed.
    gap : dict of str to ndarray (S,)
        How far each loop is from closing (0 where it closes).
    residual : ndarray (S,)
        Largest loop-closure residual (largest joint mismatch over the
        loops; the gap where a loop does not close).
    branch : ndarray of bool (S,)
        A numeric solve landed only in another assembly mode ("other branch").
    solvers : dict of str to str
        Solver that closed each loop.
    loop_residual : dict of str to ndarray (S,)
    margin : dict of str to ndarray (S,)
        Distance of each loop from its nearest singularity (0 where open).
    status : dict of str to ndarray of int8 (S,)
        :class:`solvers.base.Status` per loop.
    """

    inputs: dict[str, np.ndarray]
    joints: dict[str, np.ndarray]
    points: dict[str, np.ndarray]
    angles: dict[str, np.ndarray]
    reachable: np.ndarray
    loop_reachable: dict[str, np.ndarray]
    gap: dict[str, np.ndarray]
    residual: np.ndarray
    branch: np.ndarray
    solvers: dict[str, str]
    loop_residual: dict[str, np.ndarray] = field(default_factory=dict)
    margin: dict[str, np.ndarray] = field(default_factory=dict)
    status: dict[str, np.ndarray] = field(default_factory=dict)

    @property
    def samples(self) -> int:
        """Number of samples ``S``."""
        return int(self.reachable.shape[0])

    def pose(self, i: int = 0) -> dict[str, Any]:
        """Sample ``i`` as plain floats (JSON-ready).

        Keys: ``inputs``, ``joints``, ``points``, ``max_residual`` (the
        contract), and ``loops`` (per loop: solver, closed, residual, gap).
        """
        return {
            "inputs": {k: float(v[i]) for k, v in self.inputs.items()},
            "joints": {k: [float(v[i, 0]), float(v[i, 1])] for k, v in self.joints.items()},
            "points": {k: [float(v[i, 0]), float(v[i, 1])] for k, v in self.points.items()},
            "max_residual": float(self.residual[i]),
            "loops": {
                k: {"solver": self.solvers[k], "closed": bool(self.loop_reachable[k][i]),
                    "residual": float(self.loop_residual[k][i]) if k in self.loop_residual else 0.0,
                    "gap": float(self.gap[k][i])}
                for k in self.solvers
            },
        }


class AssemblyPlan:
    """Loop order and a solver per loop for one mechanism (see :func:`assembly_plan`).

    Attributes
    ----------
    mechanism : Mechanism
    actuators : tuple of str
        Driving pairs used as inputs (declared, else chosen by topo).
    source : str
        ``"declared"`` or ``"auto"``.
    reference_inputs : dict of str to float
        Actuator values in the reference pose.
    solvers : dict of str to str
        Solver closing each loop (``"dyad-rrr"``, ``"newton"``, ...).
    loops : tuple of Loop
    steps : tuple of Step
    drives : tuple of Drive
    scale : float
        Size of the mechanism (diagonal of its reference bounding box).
    warnings : tuple of str
    """

    def __init__(self, mechanism: Mechanism, solver: str = "auto", *, lengths: bool = False,
                 actuators: tuple | None = None):
        self.mechanism = mechanism
        self.loops = find_loops(mechanism)
        if actuators is not None:
            chosen, self.source = actuators, "declared"
        elif mechanism.actuators:
            chosen, self.source = mechanism.actuators, "declared"
        else:
            from topo.structure.driving import choose_driving_pairs  # lazily: POC/DOF work is not needed to solve

            chosen = tuple(default_actuator(mechanism, pair) for pair in choose_driving_pairs(mechanism))
            self.source = "auto"
        self.drives = drives(mechanism, chosen, declared=self.source == "declared")
        self.actuators = tuple(d.name for d in self.drives)
        self.reference_inputs = {d.name: d.reference for d in self.drives}
        self.scale = _scale(mechanism)
        self._local = _geometry(mechanism, lengths)
        planner = _Plan(mechanism, self.drives, self._local, self.loops, self.scale, solver)
        planner.run()
        self.steps = tuple(planner.steps)
        self.warnings = tuple(planner.warnings)
        self._group = planner.group
        self.solvers = {}
        for loop in self.loops:
            step = next(s for s in self.steps if loop.id in s.loops)
            self.solvers[loop.id] = step.solver or "placement"
        self._loop_step = {loop.id: next(i for i, s in enumerate(self.steps) if loop.id in s.loops)
                           for loop in self.loops}
        # report a pin from the link on it placed first: the ground's pins stay constants and a
        # crank tip depends on its crank's actuator only (a sweep then computes it on that axis)
        placed_at = {mechanism.ground: -1}
        for i, step in enumerate(self.steps):
            for link in (step.links if step.kind != "turn" else ()):
                placed_at.setdefault(link, i)
        self._first_link = {pin: min(mechanism.pin_links(pin), key=lambda l: placed_at.get(l, len(self.steps)))
                            for pin in mechanism.pins}
        for joint in mechanism.joints:
            if joint.kind is JointKind.P:
                self._first_link[joint.pin] = joint.links[1]
        self._reference_xy = {pin: mechanism.pin_position(pin) for pin in mechanism.pins}
        self._reference_xy.update({p.name: p.at for p in mechanism.points})

    def __repr__(self) -> str:
        return f"<AssemblyPlan {self.mechanism.name}: {self.solvers}>"

    # -- public --------------------------------------------------------------
    def check(self, values: Mapping[str, Any]) -> None:
        """Refuse unknown actuators, non-finite values and values outside ranges (UsageError)."""
        check_values(self.drives, values)

    def describe(self) -> list[str]:
        """One line per closure step, for people."""
        lines = []
        for step in self.steps:
            if step.kind == "close":
                lines.append(f"{'+'.join(step.loops) or '-':<8} {step.solver:<9} {step.detail}")
        return lines

    def solve(self, inputs: Mapping[str, Any] | None = None, *, path: bool = False) -> Solution:
        """Positions for actuator values (arrays broadcast; unset actuators keep reference values).

        Parameters
        ----------
        inputs : mapping of str to array_like, optional
            Values per actuator. The samples are the broadcast shape of all
            values, flattened in C order.
        path : bool
            The samples are a path in order (1-D): numeric loops follow it
            sample to sample instead of starting from the reference pose.

        Raises
        ------
        UsageError
            For an unknown actuator or a value that is not a finite number.
        """
        values, shape = self._values(inputs or {})
        if path and len(shape) > 1:
            raise UsageError("a path of inputs must be one-dimensional")
        state = self._evaluate(values, path=path)
        return self._solution(state, values, shape)

    # -- internals -----------------------------------------------------------
    def _values(self, inputs: Mapping[str, Any]):
        names = set(self.actuators)
        for name in inputs:
            if name not in names:
                raise UsageError(f"{name!r} is not an actuator of {self.mechanism.name}; "
                                 f"the actuators are {', '.join(self.actuators)}")
        arrays = []
        for d in self.drives:
            try:
                a = np.asarray(inputs.get(d.name, d.reference), dtype=float)
            except (TypeError, ValueError):
                raise UsageError(f"{d.name}: values must be numbers") from None
            if not np.all(np.isfinite(a)):
                raise UsageError(f"{d.name}: values must be finite numbers")
            arrays.append(a)
        try:
            shape = np.broadcast_shapes(*(a.shape for a in arrays)) if arrays else ()
        except ValueError:
            raise UsageError("actuator value arrays do not broadcast together: "
                             + ", ".join(f"{d.name} {a.shape}" for d, a in zip(self.drives, arrays))) from None
        return arrays, shape

    def _world(self, state: _State, link: str, xy) -> tuple:
        body, (ax, ay) = state.anchor[link]
        if xy == body:
            return ax, ay
        c, s = state.rot[self._group[link]]
        x, y = xy[0] - body[0], xy[1] - body[1]
        return c * x - s * y + ax, s * x + c * y + ay

    def _evaluate(self, values: list, *, path: bool = False, detail: bool = True) -> _State:
        """Run the steps on values that broadcast; return the state (not flattened).

        With ``detail`` false, closed-form solvers skip margins and gaps (a sweep needs
        only which poses close and where the joints are) and each loop's entry in
        ``state.loops`` holds a boolean "closed" array instead of the status codes.
        """
        state = _State(self.mechanism.ground)
        state.values = values
        for d, v in zip(self.drives, values):
            if d.kind is JointKind.R:
                delta = np.radians(v - d.reference)
                state.turn.append((np.cos(delta), np.sin(delta), delta))
            else:
                state.turn.append(None)
                state.slide[d.name] = v
        for step in self.steps:
            if step.kind == "turn":
                c0, s0 = state.rot[step.source]
                c1, s1, _ = state.turn[step.drive]
                s1 = s1 if step.sign > 0 else -s1
                if step.source == self.mechanism.ground:
                    state.rot[step.group] = (c1, s1)
                else:
                    state.rot[step.group] = (c0 * c1 - s0 * s1, s0 * c1 + c0 * s1)
                state.valid_rot[step.group] = state.valid_rot[step.source]
            elif step.kind == "place":
                self._place(state, step.via[0], True)
            else:
                self._close(state, step, path, detail)
        return state

    def _place(self, state: _State, via: _Via, ok) -> None:
        link = via.link
        src_xy = self._world(state, via.source, self._local[(via.source, via.site)])
        x, y = src_xy
        if via.slide_sign:
            c, s = state.rot[self._group[link]]
            ux, uy = via.axis
            amount = via.slide_sign * state.slide[via.site]
            x, y = x + amount * (c * ux - s * uy), y + amount * (s * ux + c * uy)
        state.anchor[link] = (self._local[(link, via.site)], (x, y))
        valid = state.valid_pos[via.source] & state.valid_rot[self._group[link]]
        state.valid_pos[link] = valid & ok

    def _close(self, state: _State, step: Step, path: bool, detail: bool = True) -> None:
        params: dict[str, Any] = {}
        for name, parts in step.offsets:
            x = y = 0.0
            for kind, ref, vec, sign in parts:
                if kind == "point":
                    px, py = self._world(state, ref, vec)
                else:
                    c, s = state.rot[ref]
                    px, py = c * vec[0] - s * vec[1], s * vec[0] + c * vec[1]
                x, y = (x + px, y + py) if sign > 0 else (x - px, y - py)
            params[name] = (x, y)
        for name, group, axis in step.directions:
            c, s = state.rot[group]
            params[name] = (c * axis[0] - s * axis[1], s * axis[0] + c * axis[1])
        for name, kind, drive, sign in step.relation_values:
            params[name] = sign * (state.turn[drive][2] if kind == "angle" else state.values[drive])
        upstream = True
        for link in step.depends_links:
            upstream = upstream & state.valid_pos[link]
        for group in step.depends_groups:
            upstream = upstream & state.valid_rot[group]
        solver = solver_registry.get_solver(step.solver)
        result = solver.solve(step.problem, params, scale=self.scale, path=path, detail=detail)
        ok = result.closed & upstream
        for group, rotation in zip(step.problem.angles, result.rotations):
            state.rot[group] = rotation
            state.valid_rot[group] = ok
        for joint, value in zip(step.slide_names, result.slides):
            state.slide[joint] = value
        for via in step.via:
            self._place(state, via, ok)
        if detail:
            status = np.where(upstream, result.status, Status.UPSTREAM).astype(np.int8)
        else:  # a sweep asks only which poses close: keep the boolean
            status = ok
        for loop in step.loops:
            state.loops[loop] = (status, result.gap, result.margin)

    def _loop_residual(self, state: _State, loop: Loop):
        """Largest joint mismatch around a loop (between the two loop links at each joint)."""
        worst = 0.0
        k = len(loop.links)
        for i, pin in enumerate(loop.joints):
            a, b = loop.links[i], loop.links[(i + 1) % k]
            ax, ay = self._world(state, a, self._local[(a, pin)])
            bx, by = self._world(state, b, self._local[(b, pin)])
            dx, dy = bx - ax, by - ay
            joint = next(j for j in self.mechanism.joints if j.pin == pin)
            if joint.kind is JointKind.P:  # only the offset across the slide is a mismatch
                c, s = state.rot[self._group[joint.links[0]]]
                ux, uy = joint.axis
                wx, wy = c * ux - s * uy, s * ux + c * uy
                miss = np.abs(dx * wy - dy * wx)
            else:
                miss = np.sqrt(dx * dx + dy * dy)
            worst = np.maximum(worst, miss)
        return worst

    def _solution(self, state: _State, values: list, shape: tuple) -> Solution:
        size = int(np.prod(shape)) if shape else 1

        def flat(a, dtype=float):
            return np.array(np.broadcast_to(np.asarray(a, dtype=dtype), shape), dtype=dtype).reshape(size)

        loop_ok, gap, margin, status, residual_of = {}, {}, {}, {}, {}
        for loop in self.loops:
            if loop.id in state.loops:
                st, g, mg = state.loops[loop.id]
                st = flat(st, np.int8)
            else:  # completed by placements alone: closed if its joints meet
                st = None
                g = mg = 0.0
            res = flat(self._loop_residual(state, loop))
            if st is None:
                closed = res <= RESIDUAL_TOLERANCE * self.scale
                st = np.where(closed, Status.CLOSED, Status.UNREACHABLE).astype(np.int8)
                g = np.where(closed, 0.0, res)
            status[loop.id] = st
            loop_ok[loop.id] = st == Status.CLOSED
            gap[loop.id] = flat(g)
            margin[loop.id] = flat(mg)
            residual_of[loop.id] = np.where(loop_ok[loop.id], res, gap[loop.id])
        reachable = np.ones(size, dtype=bool)
        branch = np.zeros(size, dtype=bool)
        for loop in self.loops:
            reachable &= loop_ok[loop.id]
            branch |= status[loop.id] == Status.OTHER_BRANCH
        residual = np.zeros(size)
        for r in residual_of.values():
            residual = np.maximum(residual, r)
        joints, points, angles = {}, {}, {}
        for pin in self.mechanism.pins:
            link = self._first_link[pin]
            x, y = self._world(state, link, self._local[(link, pin)])
            ref = self._reference_xy[pin]
            joints[pin] = np.stack([np.where(reachable, flat(x), ref[0]), np.where(reachable, flat(y), ref[1])], 1)
        for point in self.mechanism.points:
            x, y = self._world(state, point.link, self._local[(point.link, point.name)])
            ref = self._reference_xy[point.name]
            points[point.name] = np.stack([np.where(reachable, flat(x), ref[0]),
                                           np.where(reachable, flat(y), ref[1])], 1)
        for link in self.mechanism.links:
            c, s = state.rot[self._group[link.name]]
            angles[link.name] = np.where(reachable, np.arctan2(flat(s), flat(c)), 0.0)
        inputs = {d.name: flat(v) for d, v in zip(self.drives, values)}
        return Solution(inputs=inputs, joints=joints, points=points, angles=angles, reachable=reachable,
                        loop_reachable=loop_ok, gap=gap, residual=residual, branch=branch,
                        solvers=dict(self.solvers), loop_residual=residual_of, margin=margin, status=status)

    def failure(self, solution: Solution, i: int = 0) -> UnreachableError | None:
        """The error for sample ``i`` if it did not assemble (the first loop at fault), else None."""
        if solution.reachable[i]:
            return None
        settings = ", ".join(f"{k}={float(v[i]):g}" for k, v in solution.inputs.items())
        units = self.mechanism.units
        ordered = sorted(self.loops, key=lambda l: self._loop_step[l.id])
        for loop in ordered:
            st = int(solution.status[loop.id][i])
            if st in (Status.CLOSED, Status.UPSTREAM):
                continue
            where = f"loop {loop.id} ({loop.kind}: {' '.join(loop.joints)})"
            gap = float(solution.gap[loop.id][i])
            if st == Status.UNREACHABLE:
                msg = (f"{where} cannot be assembled at {settings}: it is {gap:.6g} {units} from closing")
            elif st == Status.INDETERMINATE:
                msg = (f"{where} is indeterminate at {settings}: the ends of its dyad coincide and its "
                       "links can turn freely")
            else:
                msg = (f"{where} closes at {settings} only in another assembly mode than the reference "
                       "pose (other branch)")
            return UnreachableError(msg, loop=loop.id, gap=gap)
        return UnreachableError(f"the mechanism cannot be assembled at {settings}")  # pragma: no cover


# --------------------------------------------------------------------------
# public functions
# --------------------------------------------------------------------------
_CACHE: OrderedDict[tuple, tuple[Mechanism, AssemblyPlan]] = OrderedDict()
_CACHE_SIZE = 32


def assembly_plan(mechanism: Mechanism, solver: str = "auto") -> AssemblyPlan:
    """The assembly plan of ``mechanism`` (cached per mechanism object and solver).

    Parameters
    ----------
    mechanism : Mechanism
    solver : str
        ``"auto"`` (analytic before numeric, per loop) or a solver name
        (``"newton"``, ``"dyad-rrr"``, a plug-in's) used for every closure.

    Raises
    ------
    MechanismFileError
        When the actuators do not determine the mechanism (status 2).
    UsageError
        When the named solver cannot close some loop.
    """
    key = (id(mechanism), solver)
    hit = _CACHE.get(key)
    if hit is not None and hit[0] is mechanism:
        _CACHE.move_to_end(key)
        return hit[1]
    plan = AssemblyPlan(mechanism, solver)
    _CACHE[key] = (mechanism, plan)
    while len(_CACHE) > _CACHE_SIZE:
        _CACHE.popitem(last=False)
    return plan


def solve_pose(mechanism: Mechanism, inputs: Mapping[str, float] | None = None, solver: str = "auto") -> Solution:
    """Solve one pose (S = 1).

    Raises
    ------
    UnreachableError
        Naming the loop at fault (``loop``) and how far it is from closing (``gap``).
    UsageError
        For an unknown actuator or a non-number.
    """
    plan = assembly_plan(mechanism, solver)
    values = {k: float(v) if np.ndim(v) == 0 else v for k, v in (inputs or {}).items()}
    for name, value in values.items():
        if np.ndim(value) != 0:
            raise UsageError(f"{name}: solve_pose takes one value per actuator")
    solution = plan.solve(values)
    error = plan.failure(solution, 0)
    if error is not None:
        raise error
    return solution


def apply_lengths(mechanism: Mechanism) -> Mechanism:
    """Assemble the reference pose of a mechanism with ``length:`` overrides.

    Every actuator keeps the value measured on the drawing, every loop the
    drawing's assembly mode; each joint takes its solved position and each
    point keeps its coordinates in the frame of its link's first two joints.

    Raises
    ------
    MechanismFileError
        When the reference pose cannot be assembled with the new lengths
        (located at the first overridden link of the loop at fault).
    """
    if all(link.length is None for link in mechanism.links):
        return mechanism
    plan = AssemblyPlan(mechanism, "auto", lengths=True)
    solution = plan.solve({})
    error = plan.failure(solution, 0)
    if error is not None:
        loop = next((l for l in plan.loops if l.id == error.loop), None)
        culprit = next((l for l in (loop.links if loop else ()) if mechanism.link(l).length is not None),
                       next(l.name for l in mechanism.links if l.length is not None))
        line, col = mechanism.location(f"links.{culprit}")
        raise MechanismFileError([Problem(mechanism.source, line, col,
                                          f"with the link length overrides the reference pose cannot be "
                                          f"assembled: {error}")])
    pose = solution.pose(0)
    joints = tuple(replace(j, at=tuple(pose["joints"][j.pin])) for j in mechanism.joints)
    points = tuple(replace(p, at=tuple(pose["points"][p.name])) for p in mechanism.points)
    return replace(mechanism, joints=joints, points=points)


def reference_solution(mechanism: Mechanism) -> tuple[dict[str, Any], list[str]]:
    """The solved reference pose as a report entry (``solution`` of ``topo analyze``), and warnings.

    When the actuators do not determine the mechanism the pose cannot be
    solved; that is a finding of the analysis: the drawn pose is reported
    with a warning saying why.
    """
    try:
        plan = assembly_plan(mechanism)
    except MechanismFileError as exc:
        drawn = {
            "inputs": {},
            "joints": {pin: list(mechanism.pin_position(pin)) for pin in mechanism.pins},
            "points": {p.name: list(p.at) for p in mechanism.points},
            "max_residual": 0.0,
            "solved": False,
        }
        reasons = "; ".join(str(p.message) for p in exc.problems)
        return drawn, [f"the reference pose is the drawn one, not solved: {reasons}"]
    solution = plan.solve({})
    pose = solution.pose(0)
    pose["solved"] = bool(solution.reachable[0])
    warnings = list(plan.warnings)
    error = plan.failure(solution, 0)
    if error is not None:
        warnings.append(f"the reference pose does not assemble: {error}")
    return pose, warnings


def format_pose(pose: Mapping[str, Any], units: str = "", indent: str = "  ",
                defaulted: tuple[str, ...] = ()) -> list[str]:
    """Text lines for a pose dictionary (:meth:`Solution.pose`).

    ``defaulted`` names the actuators that kept their reference value.
    """
    lines = []
    if pose.get("inputs"):
        parts = [f"{k} = {v:.6g}" + (" (reference)" if k in defaulted else "") for k, v in pose["inputs"].items()]
        lines.append(f"{indent}inputs: " + ", ".join(parts))
    width = max([len(k) for k in list(pose["joints"]) + list(pose["points"])] or [1])
    for title, table in (("joints", pose["joints"]), ("points", pose["points"])):
        if not table:
            continue
        lines.append(f"{indent}{title}{f' ({units})' if units else ''}:")
        for name, (x, y) in table.items():
            lines.append(f"{indent}  {name:<{width}}  {x:12.6f} {y:12.6f}")
    for loop, info in pose.get("loops", {}).items():
        lines.append(f"{indent}loop {loop}: {info['solver']}, residual {info['residual']:.2g}"
                     + ("" if info.get("closed", True) else f", open by {info['gap']:.6g}"))
    lines.append(f"{indent}max residual {pose['max_residual']:.2g}")
    return lines
