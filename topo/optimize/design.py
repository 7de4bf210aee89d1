"""A design: a mechanism file whose numbers are parameters.

A candidate of the search is the mechanism file itself with new numbers
written in place of old ones, so that it is loaded and validated like any
file (a candidate that cannot be built fails the way a file would) and the
best one can be written out with every comment, key and format kept. The
places are found with the same located YAML nodes the loader reads
(:mod:`topo.yamlsource`).

Parameter names (the spec file's keys):

- ``JOINT.x``, ``JOINT.y``, ``POINT.x``, ``POINT.y``: a coordinate of the
  reference pose (``at``);
- ``LINK.length``: a binary link's length (its ``length:``, or the distance
  of its two joints when the file gives none: the key is then added to the
  link's ``{...}``); the points on the link keep their coordinates in the
  frame of its first two joints (the loader's rule for ``length:``), so a
  foot near the first joint stays there;
- ``GAIT.ACTUATOR.center``, ``.amplitude``, ``.phase``: the actuator's key
  frames in that gait, seen as a shape around its mean. ``center`` is the
  mean of the frame values, ``amplitude`` half their peak-to-peak range and
  ``phase`` (degrees of the cycle, 0 as written) a delay of the whole motion;
  a new amplitude scales the deviations from the mean. An actuator that
  stands still in the file (amplitude 0) moves as ``c + A sin(2 pi t / T -
  phase)``;
- ``GAIT.FOOT.cx``, ``.cy``, ``.rx``, ``.ry``, ``.phase`` (an ellipse) or
  ``.x0``, ``.y0``, ``.x1``, ``.y1`` (a line): a number of the foot path
  ``FOOT`` follows in ``GAIT``, for a gait given by foot paths (the
  ``foot_paths`` of the spec, shapes as ``topo gait --foot``). The gait's key
  frames are then those that put each foot on its path
  (:func:`topo.kinematics.footpaths.foot_gait`, inverse kinematics on the
  candidate's own geometry), the file's design included; their count, the
  period and the contacts stay as written.

Examples
--------
>>> text = "joints:\\n  A: {links: [g, c], at: [0, 1.5]}  # pivot\\n"
>>> site = number_at(text, 2, 30)
>>> text[site.start:site.end]
'1.5'
>>> yaml_number(1e-05), yaml_number(2.0), yaml_number(0.1 + 0.2)
('1.0e-05', '2.0', '0.30000000000000004')
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from topo.analysis import assembly_plan
from topo.errors import MechanismFileError, Problem
from topo.loader import load_node
from topo.model import Mechanism
from topo.yamlsource import Node, parse_text

__all__ = ["Design", "Site", "number_at", "yaml_number", "foot_path", "GAIT_FIELDS", "FOOT_FIELDS"]

#: The gait components a parameter can name.
GAIT_FIELDS = ("center", "amplitude", "phase")

#: The numbers of a foot path, by its shape (``topo gait --foot``).
FOOT_FIELDS = {"ellipse": ("cx", "cy", "rx", "ry", "phase"), "line": ("x0", "y0", "x1", "y1")}


def foot_path(shape: str) -> tuple[str, dict[str, float]]:
    """The kind and numbers of a foot path ``ellipse:cx,cy,rx,ry[,phase]`` or ``line:x0,y0,x1,y1``.

    >>> foot_path("ellipse:1,2,0.5,0.25")
    ('ellipse', {'cx': 1.0, 'cy': 2.0, 'rx': 0.5, 'ry': 0.25, 'phase': 0.0})

    Raises
    ------
    ValueError
        For any other text.
    """
    kind, _, rest = str(shape).partition(":")
    fields = FOOT_FIELDS.get(kind)
    try:
        numbers = [float(v) for v in rest.split(",")]
    except ValueError:
        numbers = []
    if kind == "ellipse" and len(numbers) == 4:
        numbers.append(0.0)
    if fields is None or len(numbers) != len(fields) or not all(math.isfinite(v) for v in numbers):
        raise ValueError(f"expected ellipse:cx,cy,rx,ry[,phase] or line:x0,y0,x1,y1, found {shape!r}")
    return kind, dict(zip(fields, numbers, strict=True))

_TOKEN = re.compile(r"[^\s,\]\}#]+")


def yaml_number(value: float) -> str:
    """``value`` as a YAML plain scalar that every YAML reader reads back as this number.

    YAML 1.1 (PyYAML) takes ``1e-05`` for text: its floats need a dot.
    """
    text = repr(float(value))
    if "e" in text and "." not in text:
        mantissa, exponent = text.split("e")
        text = f"{mantissa}.0e{exponent}"
    return text


@dataclass(frozen=True, slots=True)
class Site:
    """Characters ``[start, end)`` of the file: a number, or an insertion point (start == end).

    ``path`` leads from the document's root to the number's YAML node (keys
    and indices; for an insertion, to the mapping that gains the key
    ``path[-1]``), so a candidate is built from the parsed document without
    parsing its text again.
    """

    start: int
    end: int
    path: tuple[str | int, ...] = ()
    prefix: str = ""
    suffix: str = ""


def _with_value(node: Node, path: Sequence[str | int], value: float) -> Node:
    """``node`` with the scalar at ``path`` set to ``value`` (a missing last key is added)."""
    if not path:
        return Node(value, node.line, node.column)
    head, rest = path[0], path[1:]
    if node.is_seq:
        items = list(node.value)
        items[int(head)] = _with_value(items[int(head)], rest, value)
        return Node(items, node.line, node.column)
    children = dict(node.value)
    keys = dict(node.keys or {})
    child = children.get(str(head), Node(None, node.line, node.column))
    children[str(head)] = _with_value(child, rest, value)
    keys.setdefault(str(head), Node(str(head), node.line, node.column))
    return Node(children, node.line, node.column, keys)


def _offsets(text: str) -> list[int]:
    starts = [0]
    for m in re.finditer("\n", text):
        starts.append(m.end())
    return starts


def number_at(text: str, line: int, column: int, starts: Sequence[int] | None = None,
              path: tuple[str | int, ...] = ()) -> Site:
    """The plain number token that starts at 1-based ``line``:``column`` of ``text``."""
    starts = starts if starts is not None else _offsets(text)
    start = starts[line - 1] + column - 1
    m = _TOKEN.match(text, start)
    end = m.end() if m else start
    return Site(start, end, path)


@dataclass(frozen=True, slots=True)
class _Coordinate:
    site: Site
    start_value: float


@dataclass(frozen=True, slots=True)
class _GaitTrack:
    """One actuator's key frames in one gait: the sites of its values."""

    sites: tuple[Site, ...]
    values: tuple[float, ...]

    @property
    def center(self) -> float:
        return float(np.mean(self.values))

    @property
    def amplitude(self) -> float:
        return (max(self.values) - min(self.values)) / 2.0

    def frames(self, center: float, amplitude: float, phase: float) -> list[float]:
        """The frame values for a new centre, amplitude and phase (degrees of the cycle)."""
        n = len(self.values)
        t = np.arange(n) / n - phase / 360.0
        if self.amplitude > 0:
            base = np.asarray(self.values + (self.values[0],), dtype=float)
            shape = np.interp(np.mod(t, 1.0), np.arange(n + 1) / n, base)
            return list(center + (shape - self.center) * (amplitude / self.amplitude))
        return list(center + amplitude * np.sin(2.0 * math.pi * t))


class Design:
    """The numbers of a mechanism file that a search may change.

    Parameters
    ----------
    text : str
        The mechanism file.
    file : str
        Its name in messages.
    names : sequence of str
        Parameter names (see the module docstring).
    where : mapping of str to (file, line, column), optional
        Where each name is written (the spec file), for the messages about
        names that do not fit; default: the start of ``file``.
    foot_paths : mapping of str to mapping of str to str, optional
        ``{GAIT: {FOOT: SHAPE}}``: gaits given by foot paths (checked by the
        spec, :func:`foot_path`).

    Raises
    ------
    MechanismFileError
        When the file does not load, or a name does not fit it.
    """

    def __init__(self, text: str, file: str, names: Sequence[str],
                 where: Mapping[str, tuple[str, int, int]] | None = None,
                 foot_paths: Mapping[str, Mapping[str, str]] | None = None):
        self.text = text
        self.file = file
        self.names = tuple(names)
        self.feet = {gait: {foot: foot_path(shape) for foot, shape in paths.items()}
                     for gait, paths in (foot_paths or {}).items()}
        self._foot_parts: dict[str, tuple[str, str, str]] = {}
        self._root = parse_text(text, file)
        self.mechanism = load_node(self._root, file)
        self._starts = _offsets(text)
        self._coordinates: dict[str, _Coordinate] = {}
        self._gait_parts: dict[str, tuple[str, str, str]] = {}
        self._tracks: dict[tuple[str, str], _GaitTrack] = {}
        problems: list[Problem] = []
        for gait in self.feet:
            message = self._add_foot_gait(gait)
            if message:
                problems.append(Problem(file, 1, 1, message))
        for name in self.names:
            message = self._add(name)
            if message:
                problems.append(Problem(*(where or {}).get(name, (file, 1, 1)), message))
        if problems:
            raise MechanismFileError(problems)

    # -- finding the numbers -------------------------------------------------------------
    def _section(self, key: str) -> dict[str, Node]:
        node = self._root.value.get(key) if self._root.is_map else None
        return node.value if node is not None and node.is_map else {}

    def _number(self, node: Node, path: tuple[str | int, ...]) -> _Coordinate:
        site = number_at(self.text, node.line, node.column, self._starts, path)
        return _Coordinate(site, float(node.value))

    def _add(self, name: str) -> str | None:
        parts = name.split(".")
        if len(parts) == 2 and parts[1] in ("x", "y"):
            owner, axis = parts
            section = "joints" if owner in self._section("joints") else "points"
            entry = self._section(section).get(owner)
            if entry is None or not entry.is_map or "at" not in entry.value or not entry.value["at"].is_seq:
                return (f"parameter {name!r}: no joint or point {owner!r} with a drawn position "
                        f"in {self.file}")
            index = "xy".index(axis)
            self._coordinates[name] = self._number(entry.value["at"].value[index], (section, owner, "at", index))
            return None
        if len(parts) == 2 and parts[1] == "length":
            return self._add_length(name, parts[0])
        if len(parts) == 3 and parts[0] in self.feet and parts[1] in self.feet[parts[0]]:
            gait, foot, part = parts
            kind, _ = self.feet[gait][foot]
            if part not in FOOT_FIELDS[kind]:
                return (f"parameter {name!r}: the {kind} foot path of {foot} in gait {gait} has the numbers "
                        f"{', '.join(FOOT_FIELDS[kind])}")
            self._foot_parts[name] = (gait, foot, part)
            return None
        if len(parts) == 3 and parts[2] in GAIT_FIELDS:
            gait, actuator, _ = parts
            entry = self._section("gaits").get(gait)
            if entry is None:
                return f"parameter {name!r}: no gait {gait!r} in {self.file}"
            if gait in self.feet:
                return f"parameter {name!r}: gait {gait} is given by its foot paths; search their numbers"
            if actuator not in {a.joint for a in self.mechanism.actuators}:
                return f"parameter {name!r}: no actuator {actuator!r} in {self.file}"
            self._tracks[(gait, actuator)] = self._track(gait, actuator)
            self._gait_parts[name] = (gait, actuator, parts[2])
            return None
        return (f"parameter {name!r}: expected JOINT.x, JOINT.y, POINT.x, POINT.y, LINK.length, "
                f"GAIT.ACTUATOR.center/amplitude/phase or GAIT.FOOT.NUMBER of a foot path")

    def _track(self, gait: str, actuator: str) -> _GaitTrack:
        frames = self._section("gaits")[gait].value["frames"].value
        sites = tuple(self._number(frame.value[actuator], ("gaits", gait, "frames", i, actuator)).site
                      for i, frame in enumerate(frames))
        return _GaitTrack(sites, tuple(float(frame.value[actuator].value) for frame in frames))

    def _add_foot_gait(self, gait: str) -> str | None:
        if gait not in self._section("gaits"):
            return f"foot_paths: no gait {gait!r} in {self.file}"
        actuators = [a.joint for a in self.mechanism.actuators]
        if any(set(frame) != set(actuators) for frame in self.mechanism.gait(gait).frames):
            return f"foot_paths: every frame of gait {gait} must give every actuator ({', '.join(actuators)})"
        for actuator in actuators:
            self._tracks[(gait, actuator)] = self._track(gait, actuator)
        return None

    def _add_length(self, name: str, link: str) -> str | None:
        entry = self._section("links").get(link)
        if entry is None:
            return f"parameter {name!r}: no link {link!r} in {self.file}"
        pins = self.mechanism.link_pins(link)
        if len(pins) != 2:
            return f"parameter {name!r}: only a binary link (two joints) has a length, {link!r} has {len(pins)}"
        if entry.is_map and "length" in entry.value:
            self._coordinates[name] = self._number(entry.value["length"], ("links", link, "length"))
            return None
        a, b = (self.mechanism.pin_position(p) for p in pins)
        drawn = math.hypot(b[0] - a[0], b[1] - a[1])
        start = self._starts[entry.line - 1] + entry.column - 1
        path = ("links", link, "length")
        if self.text.startswith("{}", start):
            site = Site(start + 1, start + 1, path, "length: ", "")
        elif self.text.startswith("{", start):
            site = Site(start + 1, start + 1, path, "length: ", ", ")
        else:
            return (f"parameter {name!r}: write the link as a flow mapping ({link}: {{}}) or give it "
                    f"a length: key, so the length can be written into the file")
        self._coordinates[name] = _Coordinate(site, drawn)
        return None

    # -- values --------------------------------------------------------------------------
    def start_values(self) -> dict[str, float]:
        """Each parameter's value in the file."""
        out = {}
        for name in self.names:
            if name in self._coordinates:
                out[name] = self._coordinates[name].start_value
            elif name in self._foot_parts:
                gait, foot, part = self._foot_parts[name]
                out[name] = self.feet[gait][foot][1][part]
            else:
                gait, actuator, part = self._gait_parts[name]
                track = self._tracks[(gait, actuator)]
                out[name] = {"center": track.center, "amplitude": track.amplitude, "phase": 0.0}[part]
        return out

    def _edits(self, values: Mapping[str, float]) -> list[tuple[Site, float]]:
        start = self.start_values()
        full = {**start, **values}
        edits: list[tuple[Site, float]] = []
        for name, coordinate in self._coordinates.items():
            if name in values:
                edits.append((coordinate.site, full[name]))
        for (gait, actuator), track in self._tracks.items():
            if gait in self.feet:
                continue  # its frames come from the foot paths (_foot_edits)
            key = f"{gait}.{actuator}."
            if not any(key + part in values for part in GAIT_FIELDS):
                continue
            parts = {part: full.get(key + part, {"center": track.center, "amplitude": track.amplitude,
                                                   "phase": 0.0}[part]) for part in GAIT_FIELDS}
            for site, value in zip(track.sites, track.frames(**parts), strict=True):
                edits.append((site, float(value)))
        return edits

    def shapes(self, values: Mapping[str, float]) -> dict[str, dict[str, str]]:
        """The foot paths ``{GAIT: {FOOT: SHAPE}}`` with ``values`` written in."""
        out: dict[str, dict[str, str]] = {}
        for gait, feet in self.feet.items():
            out[gait] = {}
            for foot, (kind, numbers) in feet.items():
                given = [values.get(f"{gait}.{foot}.{part}", numbers[part]) for part in FOOT_FIELDS[kind]]
                out[gait][foot] = f"{kind}:" + ",".join(repr(float(v)) for v in given)
        return out

    def _foot_edits(self, geometry: Mechanism, values: Mapping[str, float]) -> list[tuple[Site, float]]:
        """The key frames of the foot-path gaits, solved on ``geometry`` (the candidate without them)."""
        from topo.kinematics.footpaths import foot_gait

        edits = []
        for gait, shapes in self.shapes(values).items():
            written = geometry.gait(gait)
            solved = foot_gait(assembly_plan(geometry), gait, shapes, period=written.period,
                               frames=len(written.frames))
            for (name, actuator), track in self._tracks.items():
                if name == gait:
                    edits += [(site, float(frame[actuator])) for site, frame in zip(track.sites, solved.frames,
                                                                                    strict=True)]
        return edits

    def _all_edits(self, values: Mapping[str, float]) -> tuple[list[tuple[Site, float]], Node]:
        edits = self._edits(values)
        root = self._root
        for site, value in edits:
            root = _with_value(root, site.path, value)
        if self.feet:
            more = self._foot_edits(load_node(root, self.file), values)
            for site, value in more:
                root = _with_value(root, site.path, value)
            edits += more
        return edits, root

    def render(self, values: Mapping[str, float]) -> str:
        """The file with ``values`` written in (names not given keep their file values)."""
        text = self.text
        for site, value in sorted(self._all_edits(values)[0], key=lambda e: e[0].start, reverse=True):
            text = text[:site.start] + site.prefix + yaml_number(value) + site.suffix + text[site.end:]
        return text

    def build(self, values: Mapping[str, float]) -> Mechanism:
        """The mechanism with ``values``, as loading :meth:`render`'s text would give it.

        Built from the document parsed once, with the numbers replaced in its
        nodes; a file error when it cannot be built.
        """
        return load_node(self._all_edits(values)[1], self.file)
