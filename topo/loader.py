"""Loading and validating mechanism files.

A mechanism file (format: the README's "Mechanism files" section) is read
safely with :mod:`topo.yamlsource`, checked completely, and turned into one
immutable :class:`topo.model.Mechanism`. Every problem found is collected and
reported together, each located as ``FILE:LINE:COL: message``; nothing is
half-loaded.

Examples
--------
>>> m = load("four-bar")
>>> len(m.links), len(m.joints)
(4, 4)
>>> load_text("name: x\\nlinks: {ground: {}, a: {}}\\nlnks: 1\\n"
...           "joints: {A: {links: [ground, a], at: [0, 0]}}\\n", "m.yaml")
Traceback (most recent call last):
    ...
topo.errors.MechanismFileError: m.yaml:3:1: unknown key 'lnks' in the mechanism (did you mean 'links'?)
"""

from __future__ import annotations

import difflib
import math
import os
import re
from collections.abc import Iterable
from pathlib import Path
from types import MappingProxyType
from typing import Any

from mechanisms import bundled_names, bundled_path
from topo.analysis import Analysis
from topo.errors import MechanismFileError, Problem, UsageError
from topo.kinematics.lengths import apply_lengths
from topo.model import (
    UNIT_SCALE,
    Actuator,
    Gait,
    Joint,
    JointKind,
    Link,
    Mechanism,
    Point,
    ServoCalibration,
    command_problems,
)
from topo.yamlsource import Node, is_number, parse_text

__all__ = ["load", "load_file", "load_text", "load_node", "resolve"]

TOP_KEYS = ("name", "description", "units", "ground", "output", "include", "links", "joints",
            "points", "actuators", "hardware", "gaits")
INCLUDE_KEYS = ("file", "prefix", "links", "pins", "set", "mirror", "rotate", "offset")
LINK_KEYS = ("length",)
JOINT_KEYS = ("type", "links", "at", "axis")
POINT_KEYS = ("link", "at")
ACTUATOR_KEYS = ("range", "toward", "from", "continuous")
HARDWARE_KEYS = ("channel", "pin", "min_us", "max_us", "min_deg", "max_deg", "offset",
                 "direction", "slew_deg_per_s", "torque_nm", "kind", "stop_us", "max_speed_deg_per_s")
GAIT_KEYS = ("period", "frames", "contacts", "turns")

#: Largest mechanism file read (bytes): the lizard is 4 kB; parsing a megabyte takes seconds.
MAX_FILE_BYTES = 1_000_000

#: A pulse width outside this band is not a hobby servo's; refuse it as a typo.
PULSE_BAND_US = (1, 10_000)

#: Names of links, joints, points and gaits: letters, digits, ``_``, ``-``
#: and ``.``. Names are shown in terminals, plots, LaTeX and the GUI page;
#: none of them can carry markup, quotes, spaces or control characters.
#: (``#`` is the loader's own, in the pair names ``J#2``, ``J#3``, ...)
NAME_PATTERN = re.compile(r"[\w.-]")


def name_problem(name: str) -> str | None:
    """Why ``name`` cannot name a link, joint, point or gait, or None if it can.

    >>> name_problem("foot_fl"), name_problem("R1.b-2")
    (None, None)
    >>> print(name_problem('A"><img src=x>'))
    may hold only letters, digits, '_', '-' and '.' (found '"')
    """
    if not name:
        return "must not be empty"
    for char in name:
        if not NAME_PATTERN.fullmatch(char):
            if char == "#":
                return "must not contain '#' (reserved for pin pairs)"
            return f"may hold only letters, digits, '_', '-' and '.' (found {char!r})"
    return None


def resolve(name_or_path: str | os.PathLike) -> Path:
    """Return the file of a path or of a bundled mechanism name.

    Raises
    ------
    UsageError
        If it is neither an existing file nor a bundled name.
    """
    path = Path(name_or_path)
    text = str(name_or_path)
    try:
        if path.is_file():
            return path
        exists = path.exists()
    except OSError as exc:   # a name too long for the file system, a loop of links...
        raise UsageError(f"{_shown(text)}: cannot read: {exc.strerror or exc}") from None
    if text in bundled_names():
        return bundled_path(text)
    if exists:
        raise UsageError(f"{text}: not a file")
    close = difflib.get_close_matches(text, bundled_names(), n=1)
    hint = f" (did you mean {close[0]!r}?)" if close else "; 'topo list' shows the bundled ones"
    raise UsageError(f"{text}: no such file or bundled mechanism{hint}")


def load(name_or_path: str | os.PathLike) -> Mechanism:
    """Load a mechanism from a file path or a bundled mechanism name."""
    return load_file(resolve(name_or_path))


def _shown(path: str, limit: int = 120) -> str:
    """A path for a message, its middle cut out when it is very long."""
    return path if len(path) <= limit else f"{path[:40]}...{path[-60:]} ({len(path)} characters)"


def load_file(path: str | os.PathLike, _including: frozenset[str] = frozenset()) -> Mechanism:
    """Load and validate a mechanism file.

    Raises
    ------
    MechanismFileError
        With every problem of the file, located.
    UsageError
        If the file cannot be read.
    """
    display = str(path)
    try:
        with open(path, "rb") as stream:
            raw = stream.read(MAX_FILE_BYTES + 1)
    except OSError as exc:
        raise UsageError(f"{_shown(display)}: cannot read: {exc.strerror or exc}") from None
    if len(raw) > MAX_FILE_BYTES:
        line = raw.count(b"\n", 0, MAX_FILE_BYTES) + 1
        col = MAX_FILE_BYTES - (raw.rfind(b"\n", 0, MAX_FILE_BYTES) + 1) + 1
        raise MechanismFileError([Problem(display, line, col, f"the file is larger than {MAX_FILE_BYTES:,} bytes "
                                                              "(the limit of a mechanism file); refused")])
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = raw[: exc.start].count(b"\n") + 1
        col = exc.start - (raw.rfind(b"\n", 0, exc.start) + 1) + 1
        raise MechanismFileError([Problem(display, line, col, "the file is not UTF-8 text")]) from None
    return load_text(text, display, _including=_including | {os.path.realpath(path)})


def load_text(text: str, file: str = "<string>", _including: frozenset[str] = frozenset()) -> Mechanism:
    """Load and validate a mechanism from YAML text (``file`` names it in messages).

    ``include:`` paths are relative to the directory of ``file`` (the
    working directory for ``<string>``).
    """
    if len(text) > MAX_FILE_BYTES:
        offset = MAX_FILE_BYTES
        line = text.count("\n", 0, offset) + 1
        col = offset - (text.rfind("\n", 0, offset) + 1) + 1
        raise MechanismFileError([Problem(file, line, col, f"the text is longer than {MAX_FILE_BYTES:,} characters "
                                                           "(the limit of a mechanism file); refused")])
    return load_node(parse_text(text, file), file, _including)


def load_node(root: Node, file: str = "<string>", _including: frozenset[str] = frozenset()) -> Mechanism:
    """Validate a parsed document (:func:`topo.yamlsource.parse_text`) into a mechanism."""
    mechanism = _Checker(file, _including).mechanism(root)
    if any(link.length is not None for link in mechanism.links):  # the reference pose is re-assembled
        drawn = Analysis(mechanism)
        mechanism = apply_lengths(mechanism, drawn.actuators, drawn.loops, source=drawn.driving_source)
    return mechanism


def _suggest(word: str, options: Iterable[str]) -> str:
    close = difflib.get_close_matches(word, list(options), n=1, cutoff=0.6)
    return f" (did you mean {close[0]!r}?)" if close else ""


def _fmt(value: float) -> str:
    return f"{value:g}"


class _Checker:
    """Collects every problem of one file, then builds the model or raises."""

    def __init__(self, file: str, including: frozenset[str] = frozenset()):
        self.file = file
        self.including = including  # the files being loaded around this one (an include cycle is an error)
        self.included_at: dict[str, Node] = {}  # included link, pin or point -> its include entry
        self.problems: list[Problem] = []
        # A joint or the ground that failed to load would make later checks
        # (links without joints, defaults of actuators) report follow-on noise.
        self.broken = False
        self.locations: dict[str, tuple[int, int]] = {}
        self.joint_keys: dict[str, Node] = {}  # every joint key given, loaded or not

    # -- reporting -----------------------------------------------------
    def error(self, node: Node, message: str) -> None:
        self.problems.append(Problem(self.file, node.line, node.column, message))

    def mark(self, path: str, node: Node) -> None:
        self.locations[path] = (node.line, node.column)

    def name(self, node: Node, name: str, what: str) -> bool:
        """Report a ``what`` name outside the name charset at its key; True when it is fine."""
        problem = name_problem(name)
        if problem is not None:
            self.error(node, f"{what} name {name!r} {problem}")
        return problem is None

    def mapping(self, node: Node, what: str, allowed: Iterable[str] | None = None,
                required: Iterable[str] = ()) -> dict[str, Node] | None:
        """Check that ``node`` is a mapping with only ``allowed`` keys."""
        if not node.is_map:
            self.error(node, f"{what} must be a mapping, found {_kind(node)}")
            return None
        if allowed is not None:
            allowed = tuple(allowed)
            for key, key_node in node.keys.items():
                if key not in allowed:
                    self.error(key_node, f"unknown key {key!r} in {what}{_suggest(key, allowed)}")
        for key in required:
            if key not in node.value:
                self.error(node, f"{what} is missing the required key {key!r}")
        return {k: v for k, v in node.value.items() if allowed is None or k in allowed}

    def number(self, node: Node, what: str) -> float | None:
        if not is_number(node.value):
            self.error(node, f"{what} must be a number, found {_kind(node)}")
            return None
        if not math.isfinite(node.value):
            self.error(node, f"{what} must be finite, found {node.value}")
            return None
        return float(node.value)

    def integer(self, node: Node, what: str, low: int | None = None) -> int | None:
        value = node.value
        if not is_number(value) or not float(value).is_integer() or not math.isfinite(value):
            self.error(node, f"{what} must be a whole number, found {_kind(node)}")
            return None
        if low is not None and value < low:
            self.error(node, f"{what} must be at least {low}, found {int(value)}")
            return None
        return int(value)

    def text(self, node: Node, what: str) -> str | None:
        if not isinstance(node.value, str):
            self.error(node, f"{what} must be text, found {_kind(node)}")
            return None
        return node.value

    def vector(self, node: Node, what: str) -> tuple[float, float] | None:
        if not node.is_seq or len(node.value) != 2:
            self.error(node, f"{what} must be a pair [x, y], found {_kind(node)}")
            return None
        values = [self.number(item, f"{what} coordinate") for item in node.value]
        if None in values:
            return None
        return (values[0], values[1])

    def interval(self, node: Node, what: str) -> tuple[float, float] | None:
        if not node.is_seq or len(node.value) != 2:
            self.error(node, f"{what} must be [low, high], found {_kind(node)}")
            return None
        values = [self.number(item, f"{what} bound") for item in node.value]
        if None in values:
            return None
        lo, hi = values
        if not lo < hi:
            self.error(node, f"{what} [{_fmt(lo)}, {_fmt(hi)}] is reversed or empty: low must be below high")
            return None
        return (lo, hi)

    # -- sections ------------------------------------------------------
    def mechanism(self, root: Node) -> Mechanism:
        if not root.is_map:
            self.error(root, f"a mechanism file must be a mapping of keys (name, links, joints, ...), "
                             f"found {_kind(root)}")
            raise MechanismFileError(self.problems)
        self.mark("", root)
        required = ("name", "links") if "include" in root.value else ("name", "links", "joints")
        top = self.mapping(root, "the mechanism", TOP_KEYS, required=required)
        name = self.text(top["name"], "name") if "name" in top else None
        description = ""
        if "description" in top:
            description = self.text(top["description"], "description") or ""
        units = "mm"
        if "units" in top:
            units = self.text(top["units"], "units") or "mm"
            if units not in UNIT_SCALE:
                self.error(top["units"], f"units must be one of {', '.join(UNIT_SCALE)}, found {units!r}"
                                         f"{_suggest(units, UNIT_SCALE)}")
        links = self.links(top.get("links"))
        parts = self.includes(top.get("include"), links, units)
        links = links + [link for part, _, _ in parts for link in part.links]
        link_names = [link.name for link in links]
        joints = self.merge(self.joints(top.get("joints"), link_names), parts)
        ground = self.ground(top, root, link_names)
        output = None
        if "output" in top:
            output = self.text(top["output"], "output")
            if output is not None and output not in link_names:
                self.error(top["output"], f"output {output!r} is not a link{_suggest(output, link_names)}")
        points = self.points(top.get("points"), link_names, joints)
        points = self.included_points(points, parts, joints)
        self.topology(top.get("links"), links, joints, ground)
        actuators = self.actuators(top.get("actuators"), joints, points, ground)
        hardware = self.hardware(top.get("hardware"), actuators, joints)
        gaits = self.gaits(top.get("gaits"), actuators, hardware, joints, points)
        if self.problems:
            raise MechanismFileError(sorted(self.problems, key=lambda p: (p.line, p.column)))
        return Mechanism(
            name=name, description=description, units=units, ground=ground, output=output,
            links=tuple(links), joints=tuple(joints), points=tuple(points),
            actuators=tuple(actuators), hardware=tuple(hardware), gaits=tuple(gaits),
            source=self.file, locations=MappingProxyType(dict(self.locations)),
        )

    def links(self, node: Node | None) -> list[Link]:
        if node is None:
            return []
        items = self.mapping(node, "links")
        if items is None:
            return []
        if not items:
            self.error(node, "links is empty: a mechanism needs at least two links")
        result = []
        for name, value in items.items():
            self.mark(f"links.{name}", node.keys[name])
            self.name(node.keys[name], name, "link")
            length = None
            if value.value is not None:
                fields = self.mapping(value, f"link {name!r}", LINK_KEYS)
                if fields and "length" in fields:
                    length = self.number(fields["length"], f"length of link {name!r}")
                    if length is not None and length <= 0:
                        self.error(fields["length"], f"length of link {name!r} must be positive, "
                                                     f"found {_fmt(length)}")
                        length = None
            result.append(Link(name, length))
        return result

    def joints(self, node: Node | None, link_names: list[str]) -> list[Joint]:
        if node is None:
            return []
        items = self.mapping(node, "joints")
        if items is None:
            return []
        if not items:
            self.error(node, "joints is empty: a mechanism needs joints between its links")
        result: list[Joint] = []
        for name, value in items.items():
            key = node.keys[name]
            self.mark(f"joints.{name}", key)
            self.joint_keys[name] = key
            if not self.name(key, name, "joint"):
                self.broken = True
                continue
            fields = self.mapping(value, f"joint {name!r}", JOINT_KEYS, required=("links", "at"))
            if fields is None:
                self.broken = True
                continue
            kind = JointKind.R
            if "type" in fields:
                text = self.text(fields["type"], f"type of joint {name!r}")
                if text is not None:
                    try:
                        kind = JointKind(text)
                    except ValueError:
                        self.error(fields["type"], f"type of joint {name!r} must be 'R' or 'P', found {text!r}")
                        self.broken = True
                        continue
            at = self.vector(fields["at"], f"at of joint {name!r}") if "at" in fields else None
            members = self.joint_links(fields.get("links"), name, kind, link_names)
            axis = None
            if kind is JointKind.P:
                if "axis" not in fields:
                    self.error(value, f"P joint {name!r} needs an axis [dx, dy]")
                else:
                    axis = self.vector(fields["axis"], f"axis of joint {name!r}")
                    if axis is not None:
                        norm = math.hypot(*axis)
                        if norm == 0 or not math.isfinite(norm):
                            self.error(fields["axis"], f"axis of joint {name!r} must not be zero")
                            axis = None
                        else:
                            axis = (axis[0] / norm, axis[1] / norm)
            elif "axis" in fields:
                self.error(node.value[name].keys["axis"],
                           f"axis is only for P joints; joint {name!r} is R")
            if members is None or at is None or (kind is JointKind.P and axis is None):
                self.broken = True
                continue
            for k, other in enumerate(members[1:], start=1):
                pair = name if k == 1 else f"{name}#{k}"
                self.mark(f"joints.{pair}", key)
                result.append(Joint(pair, kind, (members[0], other), at, name, axis))
        return result

    def joint_links(self, node: Node | None, name: str, kind: JointKind,
                    link_names: list[str]) -> list[str] | None:
        if node is None:
            return None
        if not node.is_seq:
            self.error(node, f"links of joint {name!r} must be a list of link names, found {_kind(node)}")
            return None
        members = []
        ok = True
        for item in node.value:
            text = self.text(item, f"a link of joint {name!r}")
            if text is None:
                ok = False
            elif text not in link_names:
                self.error(item, f"joint {name!r} names unknown link {text!r}{_suggest(text, link_names)}")
                ok = False
            elif text in members:
                self.error(item, f"joint {name!r} lists link {text!r} twice")
                ok = False
            else:
                members.append(text)
        if len(node.value) < 2:
            self.error(node, f"joint {name!r} must connect at least two links, found {len(node.value)}")
            return None
        if kind is JointKind.P and len(node.value) != 2:
            self.error(node, f"P joint {name!r} must connect exactly two links, found {len(node.value)}")
            return None
        return members if ok else None

    # -- include: repeated sub-mechanisms ---------------------------------
    def includes(self, node: Node | None, body_links: list[Link], units: str) -> list[tuple[Any, Node, dict]]:
        """Read every ``include:`` entry into a placed :class:`topo.include.Part` (in order)."""
        if node is None:
            return []
        if not node.is_seq:
            self.error(node, f"include must be a list of entries (file, prefix, ...), found {_kind(node)}")
            return []
        taken = {link.name for link in body_links}
        parts = []
        for index, entry in enumerate(node.value):
            found = self.include(entry, index, taken, units)
            if found is None:
                self.broken = True
                continue
            parts.append(found)
            for link in found[0].links:
                taken.add(link.name)
                self.mark(f"links.{link.name}", entry)
        return parts

    def include(self, entry: Node, index: int, taken: set[str], units: str) -> tuple[Any, Node, dict] | None:
        from topo.include import place

        what = f"include {index + 1}"
        fields = self.mapping(entry, what, INCLUDE_KEYS, required=("file", "prefix"))
        if fields is None or "file" not in fields or "prefix" not in fields:
            return None
        leg = self.included_file(fields["file"], what)
        prefix = self.text(fields["prefix"], f"prefix of {what}")
        if leg is None or prefix is None:
            return None
        if not prefix or "#" in prefix:
            self.error(fields["prefix"], f"prefix of {what} must be non-empty text without '#', found {prefix!r}")
            return None
        ok = True
        if leg.units != units:
            self.error(fields["file"], f"{what}: {leg.source} is in {leg.units}, this file in {units}: "
                                       "an included file must use the same units")
            ok = False
        link_map = self.name_map(fields.get("links"), f"links of {what}", [k.name for k in leg.links],
                                 "a link of", leg.source, sorted(taken))
        pin_map = self.name_map(fields.get("pins"), f"pins of {what}", list(leg.pins), "a pin of", leg.source, None)
        if link_map is None or pin_map is None:
            return None
        for pin in pin_map:
            if any(j.kind is JointKind.P for j in leg.joints if j.pin == pin):
                self.error(fields["pins"].keys[pin], f"pins of {what}: {pin!r} is a P joint; only revolute "
                                                     "pins can be merged")
                ok = False
        for pin in leg.pins:  # a pin between mapped links only would double a pair of the body
            members = leg.pin_links(pin)
            if pin not in pin_map and all(m in link_map for m in members):
                self.error(fields.get("links", entry), f"{what}: pin {pin!r} of {leg.source} joins only links "
                                                       f"mapped onto this file's ({', '.join(members)}); map it "
                                                       f"onto a pin here with pins: {{{pin}: PIN}}")
                ok = False
        mirror = None
        if "mirror" in fields:
            mirror = self.text(fields["mirror"], f"mirror of {what}")
            if mirror not in ("x", "y"):
                if mirror is not None:
                    self.error(fields["mirror"], f"mirror of {what} must be 'x' (x -> -x) or 'y' (y -> -y), "
                                                 f"found {mirror!r}")
                ok = False
        rotate = self.number(fields["rotate"], f"rotate of {what}") if "rotate" in fields else 0.0
        offset = self.vector(fields["offset"], f"offset of {what}") if "offset" in fields else (0.0, 0.0)
        drawn = self.redrawn(fields.get("set"), what, leg)
        if not ok or rotate is None or offset is None or drawn is None:
            return None
        part = place(leg, prefix=prefix, links=link_map, pins=pin_map, drawn=drawn[0], axes=drawn[1],
                     mirror=mirror, rotate=rotate, offset=offset)
        for link in part.links:
            if link.name in taken:
                self.error(fields["prefix"], f"{what}: link {link.name!r} is already a link of this file; "
                                             "choose another prefix")
                return None
        for name in [link.name for link in part.links] + [j.name for j in part.joints] + [p.name for p in part.points]:
            self.included_at.setdefault(name, entry)
        return part, entry, fields

    def included_file(self, node: Node, what: str) -> Mechanism | None:
        text = self.text(node, f"file of {what}")
        if text is None:
            return None
        here = Path(self.file).parent if self.file != "<string>" else Path.cwd()
        candidate = Path(text) if Path(text).is_absolute() else here / text
        try:
            path = candidate if candidate.is_file() else resolve(text)
        except UsageError as exc:
            self.error(node, f"file of {what}: {exc}")
            return None
        real = os.path.realpath(path)
        if real in self.including:
            self.error(node, f"{what}: {text} includes itself (an include cycle)")
            return None
        try:
            return load_file(path, _including=self.including)
        except MechanismFileError as exc:  # located in the included file itself
            self.problems.extend(exc.problems)
        except UsageError as exc:
            self.error(node, f"file of {what}: {exc}")
        return None

    def name_map(self, node: Node | None, what: str, keys: list[str], kind: str, source: str,
                 values: list[str] | None) -> dict[str, str] | None:
        """``{INCLUDED_NAME: NAME_HERE}``; ``values`` (when given) are the names allowed here."""
        if node is None:
            return {}
        fields = self.mapping(node, what)
        if fields is None:
            return None
        result: dict[str, str] | None = {}
        for key, value in fields.items():
            target = self.text(value, f"{what}: {key}")
            if key not in keys:
                self.error(node.keys[key], f"{what}: {key!r} is not {kind} {source}{_suggest(key, keys)}")
                result = None
            elif target is not None and values is not None and target not in values:
                self.error(value, f"{what}: {target!r} is not a link of this file{_suggest(target, values)}")
                result = None
            elif target is None:
                result = None
            elif result is not None:
                result[key] = target
        return result

    def redrawn(self, node: Node | None, what: str, leg: Mechanism):
        """``set: {ACTUATOR: value}``: the included file's pins and points re-drawn there (its assembly)."""
        if node is None:
            return {}, {}
        fields = self.mapping(node, f"set of {what}")
        if fields is None:
            return None
        from topo.analysis import assembly_plan

        plan = assembly_plan(leg)
        values = {}
        for key, value in fields.items():
            if key not in plan.actuators:
                self.error(node.keys[key], f"set of {what}: {key!r} is not an actuator of {leg.source}"
                                           f"{_suggest(key, plan.actuators)}")
                return None
            number = self.number(value, f"set of {what}: {key}")
            if number is None:
                return None
            values[key] = number
        try:
            plan.check(values)
        except UsageError as exc:
            self.error(node, f"set of {what}: {exc}")
            return None
        sol = plan.solve(values)
        if not bool(sol.reachable[0]):
            self.error(node, f"set of {what}: {plan.failure(sol, 0)}")
            return None
        drawn = {pin: tuple(float(v) for v in sol.joints[pin][0]) for pin in leg.pins}
        for pair in leg.joints:
            if pair.kind is JointKind.P:
                drawn[pair.pin] = tuple(float(v) for v in sol.joints[pair.name][0])
        drawn.update({p.name: tuple(float(v) for v in sol.points[p.name][0]) for p in leg.points})
        axes = {}
        for pair in leg.joints:
            if pair.kind is JointKind.P:
                turn = float(sol.angles[pair.links[0]][0])
                c, s = math.cos(turn), math.sin(turn)
                axes[pair.name] = (c * pair.axis[0] - s * pair.axis[1], s * pair.axis[0] + c * pair.axis[1])
        return drawn, axes

    def merge(self, joints: list[Joint], parts: list[tuple[Any, Node, dict]]) -> list[Joint]:
        """Add the included pins, and the included links of merged pins to the pins they merge onto."""
        result = list(joints)
        for part, entry, fields in parts:
            names = {j.pin for j in result}
            for joint in part.joints:
                if joint.pin in names:
                    self.error(fields["prefix"], f"pin {joint.pin!r} of the included file is already a joint of "
                                                 "this file; choose another prefix")
                    self.broken = True
                    return result
            result.extend(part.joints)
            for j in part.joints:
                self.mark(f"joints.{j.name}", entry)
            pin_nodes = fields["pins"].value if "pins" in fields else {}
            by_target = {target: leg_pin for leg_pin, target in
                         ((k, v.value) for k, v in pin_nodes.items())}
            for target, members, where in part.merges:
                node = pin_nodes[by_target[target]]
                pairs = [i for i, j in enumerate(result) if j.pin == target]
                if not pairs:
                    self.error(node, f"pins of the include: {target!r} is not a joint of this file"
                                     f"{_suggest(target, sorted(names))}")
                    self.broken = True
                    continue
                first = result[pairs[0]]
                if first.kind is JointKind.P:
                    self.error(node, f"pins of the include: {target!r} is a P joint; only revolute pins merge")
                    self.broken = True
                    continue
                size = max(1e-300, *(abs(v) for j in result for v in j.at))
                if math.dist(first.at, where) > 1e-6 * size:
                    self.error(node, f"pins of the include: the included pin lands at "
                                     f"({where[0]:.6g}, {where[1]:.6g}), pin {target!r} is at "
                                     f"({first.at[0]:.6g}, {first.at[1]:.6g}); they must coincide")
                    self.broken = True
                    continue
                on_pin = [first.links[0]] + [result[i].links[1] for i in pairs]
                added = []
                for link in members:
                    if link not in on_pin:
                        name = f"{target}#{len(on_pin)}"
                        added.append(Joint(name, JointKind.R, (first.links[0], link), first.at, target))
                        self.mark(f"joints.{name}", entry)
                        on_pin.append(link)
                result[pairs[-1] + 1:pairs[-1] + 1] = added
        return result

    def included_points(self, points: list[Point], parts: list[tuple[Any, Node, dict]],
                        joints: list[Joint]) -> list[Point]:
        result = list(points)
        pins = {j.pin for j in joints}
        for part, entry, fields in parts:
            names = {p.name for p in result}
            for point in part.points:
                if point.name in names or point.name in pins:
                    self.error(fields["prefix"], f"point {point.name!r} of the included file is already a "
                                                 "point or joint of this file; choose another prefix")
                    continue
                self.mark(f"points.{point.name}", entry)
                result.append(point)
        return result

    def ground(self, top: dict[str, Node], root: Node, link_names: list[str]) -> str:
        if "ground" in top:
            ground = self.text(top["ground"], "ground")
            if ground is not None and ground not in link_names and link_names:
                self.error(top["ground"], f"ground {ground!r} is not a link{_suggest(ground, link_names)}")
                self.broken = True
            return ground or "ground"
        if link_names and "ground" not in link_names:
            where = top.get("links", root)
            self.error(where, "no ground link: name one with 'ground: LINK' or call a link 'ground'")
            self.broken = True
        return "ground"

    def points(self, node: Node | None, link_names: list[str], joints: list[Joint]) -> list[Point]:
        if node is None:
            return []
        items = self.mapping(node, "points")
        if items is None:
            return []
        pins = {j.pin for j in joints}
        result = []
        for name, value in items.items():
            key = node.keys[name]
            self.mark(f"points.{name}", key)
            self.name(key, name, "point")
            if name in pins:
                self.error(key, f"point {name!r} has the name of a joint")
                continue
            fields = self.mapping(value, f"point {name!r}", POINT_KEYS, required=POINT_KEYS)
            if not fields or len(fields) < 2:
                continue
            link = self.text(fields["link"], f"link of point {name!r}")
            if link is not None and link not in link_names:
                self.error(fields["link"], f"point {name!r} names unknown link {link!r}"
                                           f"{_suggest(link, link_names)}")
                link = None
            at = self.vector(fields["at"], f"at of point {name!r}")
            if link is not None and at is not None:
                result.append(Point(name, link, at))
        return result

    def topology(self, node: Node | None, links: list[Link], joints: list[Joint], ground: str) -> None:
        if node is None or not node.is_map or self.broken:
            return
        degree = {link.name: set() for link in links}
        for joint in joints:
            for member in joint.links:
                degree[member].add(joint.pin)
        for link in links:
            key = node.keys.get(link.name) or self.included_at[link.name]
            if not degree[link.name]:
                self.error(key, f"link {link.name!r} has no joint")
            elif link.length is not None and len(degree[link.name]) != 2:
                self.error(key, f"length is only for binary links; link {link.name!r} has "
                                f"{len(degree[link.name])} joints")
        if ground not in degree or not joints:
            return
        adjacency: dict[str, set[str]] = {name: set() for name in degree}
        for joint in joints:
            a, b = joint.links
            adjacency[a].add(b)
            adjacency[b].add(a)
        seen, todo = {ground}, [ground]
        while todo:
            for other in adjacency[todo.pop()]:
                if other not in seen:
                    seen.add(other)
                    todo.append(other)
        cut = [link.name for link in links if link.name not in seen and degree[link.name]]
        if cut:
            where = node.keys.get(cut[0]) or self.included_at[cut[0]]
            self.error(where, f"the mechanism is in several pieces: links cut off from the ground {ground!r}: "
                              f"{', '.join(cut)}")

    def actuators(self, node: Node | None, joints: list[Joint], points: list[Point],
                  ground: str) -> list[Actuator]:
        if node is None:
            return []
        items = self.mapping(node, "actuators")
        if items is None:
            return []
        by_name = {j.name: j for j in joints}
        result = []
        for name, value in items.items():
            key = node.keys[name]
            self.mark(f"actuators.{name}", key)
            if name not in by_name:
                pin = name.split("#")[0]
                if pin not in self.joint_keys:  # a joint that failed to load is reported once, there
                    self.error(key, f"actuator {name!r} is not a joint{_suggest(name, by_name)}")
                continue
            joint = by_name[name]
            fields: dict[str, Node] = {}
            if value.value is not None:
                fields = self.mapping(value, f"actuator {name!r}", ACTUATOR_KEYS)
                if fields is None:
                    continue
            rng = self.interval(fields["range"], f"range of actuator {name!r}") if "range" in fields else None
            if rng is not None and joint.kind is JointKind.R and rng[1] > rng[0] + 360:
                self.error(fields["range"], f"range of actuator {name!r} spans more than 360 degrees")
                rng = None
            continuous = False
            if "continuous" in fields:
                flag = fields["continuous"]
                if not isinstance(flag.value, bool):
                    self.error(flag, f"continuous of actuator {name!r} must be true or false, found {_kind(flag)}")
                elif flag.value and joint.kind is JointKind.P:
                    self.error(flag, f"continuous is only for R actuators (a crank that turns); {name!r} is P")
                elif flag.value and "range" in fields:
                    self.error(flag, f"a continuous actuator turns without limit: drop the range of {name!r}")
                else:
                    continuous = flag.value
            if joint.kind is JointKind.P:
                for extra in ("toward", "from"):
                    if extra in fields:
                        self.error(value.keys[extra], f"{extra!r} is only for R actuators; {name!r} is P")
                result.append(Actuator(name, rng))
                continue
            toward = self.toward(fields.get("toward"), value, joint, joints, points)
            origin = self.origin(fields.get("from"), value, joint, joints, ground)
            if toward is not None and origin is not None:
                result.append(Actuator(name, rng, toward, origin, continuous))
        return result

    def _positions(self, joints: list[Joint], points: list[Point]) -> dict[str, tuple[float, float]]:
        places = {j.pin: j.at for j in joints}
        places.update({p.name: p.at for p in points})
        return places

    def toward(self, node: Node | None, parent: Node, joint: Joint, joints: list[Joint],
               points: list[Point]) -> str | None:
        driven = joint.links[1]
        options = [j.pin for j in joints if driven in j.links and j.pin != joint.pin]
        options = list(dict.fromkeys(options)) + [p.name for p in points if p.link == driven]
        places = self._positions(joints, points)
        where = parent
        if node is None:
            if len(options) != 1 and self.broken:
                return None
            if len(options) != 1:
                found = "none" if not options else ", ".join(options)
                self.error(parent, f"actuator {joint.name!r}: name 'toward', a joint or point on the driven "
                                   f"link {driven!r} (it has {found})")
                return None
            toward = options[0]
        else:
            where = node
            toward = self.text(node, f"toward of actuator {joint.name!r}")
            if toward is None:
                return None
            if toward not in options:
                self.error(node, f"toward {toward!r} of actuator {joint.name!r} is not a joint or point on "
                                 f"the driven link {driven!r}{_suggest(toward, options)}")
                return None
        if places[toward] == joint.at:
            self.error(where, f"toward {toward!r} of actuator {joint.name!r} is at the actuator's own position")
            return None
        return toward

    def origin(self, node: Node | None, parent: Node, joint: Joint, joints: list[Joint],
               ground: str) -> str | float | None:
        base = joint.links[0]
        if node is None:
            if base != ground and self.broken:
                return None
            if base != ground:
                self.error(parent, f"actuator {joint.name!r}: 'from' is required because its base link "
                                   f"{base!r} is not the ground (a joint on {base!r} or an angle)")
                return None
            return 0.0
        if is_number(node.value):
            return self.number(node, f"from of actuator {joint.name!r}")
        text = self.text(node, f"from of actuator {joint.name!r}")
        if text is None:
            return None
        options = list(dict.fromkeys(j.pin for j in joints if base in j.links and j.pin != joint.pin))
        if text not in options:
            self.error(node, f"from {text!r} of actuator {joint.name!r} is neither an angle nor a joint on "
                             f"the base link {base!r}{_suggest(text, options)}")
            return None
        if next(j.at for j in joints if j.pin == text) == joint.at:
            self.error(node, f"from {text!r} of actuator {joint.name!r} is at the actuator's own position")
            return None
        return text

    def hardware(self, node: Node | None, actuators: list[Actuator],
                 joints: list[Joint]) -> list[ServoCalibration]:
        if node is None:
            return []
        items = self.mapping(node, "hardware")
        if items is None:
            return []
        declared = [a.joint for a in actuators]
        names = declared or [j.name for j in joints]
        channels: dict[int, str] = {}
        result = []
        for name, value in items.items():
            key = node.keys[name]
            self.mark(f"hardware.{name}", key)
            if name not in names:
                self.error(key, f"hardware {name!r} is not an actuator{_suggest(name, names)}")
                continue
            fields = self.mapping(value, f"hardware of {name!r}", HARDWARE_KEYS, required=("channel", "pin"))
            if fields is None:
                continue
            ok = "channel" in fields and "pin" in fields
            values: dict[str, Any] = {}
            for field_name in ("channel", "pin"):
                if field_name in fields:
                    values[field_name] = self.integer(fields[field_name], f"{field_name} of {name!r}", low=0)
            for field_name in ("min_us", "max_us"):
                if field_name in fields:
                    values[field_name] = self.integer(fields[field_name], f"{field_name} of {name!r}", low=1)
                    us = values[field_name]
                    if us is not None and not PULSE_BAND_US[0] <= us <= PULSE_BAND_US[1]:
                        self.error(fields[field_name], f"{field_name} of {name!r} must be within "
                                                       f"{PULSE_BAND_US[0]}..{PULSE_BAND_US[1]} us, found {us}")
                        values[field_name] = None
            for field_name in ("min_deg", "max_deg", "offset", "slew_deg_per_s", "torque_nm", "max_speed_deg_per_s"):
                if field_name in fields:
                    values[field_name] = self.number(fields[field_name], f"{field_name} of {name!r}")
            if "stop_us" in fields:
                values["stop_us"] = self.integer(fields["stop_us"], f"stop_us of {name!r}", low=1)
            if "kind" in fields:
                values["kind"] = self.text(fields["kind"], f"kind of {name!r}")
                if values["kind"] not in (None, "positional", "continuous"):
                    self.error(fields["kind"], f"kind of {name!r} must be 'positional' (a servo that holds an "
                                               f"angle) or 'continuous' (a continuous-rotation servo or motor), "
                                               f"found {values['kind']!r}")
                    values["kind"] = None
            if "direction" in fields:
                values["direction"] = self.integer(fields["direction"], f"direction of {name!r}")
                if values["direction"] not in (None, 1, -1):
                    self.error(fields["direction"], f"direction of {name!r} must be 1 or -1")
                    values["direction"] = None
            if None in values.values():
                continue
            calib = ServoCalibration(actuator=name, **values) if ok else None
            if calib is None:
                continue
            if not calib.min_us < calib.max_us:
                self.error(value, f"hardware of {name!r}: min_us {calib.min_us} must be below max_us {calib.max_us}")
                continue
            if not calib.min_deg < calib.max_deg:
                self.error(value, f"hardware of {name!r}: min_deg {_fmt(calib.min_deg)} must be below "
                                  f"max_deg {_fmt(calib.max_deg)}")
                continue
            if calib.slew_deg_per_s <= 0:
                self.error(fields["slew_deg_per_s"], f"slew_deg_per_s of {name!r} must be positive")
                continue
            if calib.torque_nm is not None and not calib.torque_nm > 0:
                self.error(fields["torque_nm"], f"torque_nm of {name!r} must be positive (the servo's rated "
                                                "torque in N*m)")
                continue
            if not self.servo_kind(calib, fields, value, actuators):
                continue
            if calib.channel in channels:
                self.error(fields["channel"], f"channel {calib.channel} of {name!r} is already used by "
                                              f"{channels[calib.channel]!r}")
                continue
            channels[calib.channel] = name
            result.append(calib)
        return result

    def servo_kind(self, calib: ServoCalibration, fields: dict[str, Node], value: Node,
                   actuators: list[Actuator]) -> bool:
        """A continuous actuator needs a continuous-rotation servo, and only it may have one."""
        name = calib.actuator
        act = next((a for a in actuators if a.joint == name), None)
        turning = act is not None and act.continuous
        if turning and not calib.continuous:
            self.error(fields.get("kind", value), f"hardware of {name!r}: a positional servo cannot turn the "
                                                  f"continuous actuator {name!r} round; give it kind: continuous "
                                                  "(a continuous-rotation servo or motor, stop_us, "
                                                  "max_speed_deg_per_s)")
            return False
        if calib.continuous and not turning:
            self.error(fields["kind"], f"hardware of {name!r}: a continuous-rotation servo holds no angle; "
                                       f"the actuator {name!r} must be continuous: true")
            return False
        for key in ("stop_us", "max_speed_deg_per_s"):
            if key in fields and not calib.continuous:
                self.error(fields[key], f"{key} of {name!r} is for kind: continuous")
                return False
        if not calib.max_speed_deg_per_s > 0:
            self.error(fields["max_speed_deg_per_s"], f"max_speed_deg_per_s of {name!r} must be positive")
            return False
        if not calib.min_us < calib.stop < calib.max_us:
            self.error(fields.get("stop_us", value), f"stop_us {calib.stop} of {name!r} must lie between "
                                                     f"min_us {calib.min_us} and max_us {calib.max_us}")
            return False
        return True

    def gaits(self, node: Node | None, actuators: list[Actuator], hardware: list[ServoCalibration],
              joints: list[Joint], points: list[Point]) -> list[Gait]:
        if node is None:
            return []
        items = self.mapping(node, "gaits")
        if items is None:
            return []
        declared = {a.joint: a for a in actuators}
        calib = {h.actuator: h for h in hardware}
        pair_names = [j.name for j in joints]
        point_names = [p.name for p in points]
        result = []
        for name, value in items.items():
            self.mark(f"gaits.{name}", node.keys[name])
            self.name(node.keys[name], name, "gait")
            fields = self.mapping(value, f"gait {name!r}", GAIT_KEYS, required=("period", "frames"))
            if fields is None or "period" not in fields or "frames" not in fields:
                continue
            period = self.number(fields["period"], f"period of gait {name!r}")
            if period is not None and period <= 0:
                self.error(fields["period"], f"period of gait {name!r} must be positive, found {_fmt(period)}")
                period = None
            frames = self.frames(fields["frames"], name, declared, calib, pair_names)
            contacts = None
            if "contacts" in fields:
                contacts = self.contacts(fields["contacts"], name, frames, point_names)
            turns = self.turns(fields["turns"], name, declared) if "turns" in fields else {}
            if period is None or frames is None or turns is None or (contacts is None and "contacts" in fields):
                continue
            wrapping = frozenset(a.joint for a in actuators if a.full_turn)
            gait = Gait(name, period, tuple(MappingProxyType(f) for f in frames), contacts,
                        MappingProxyType(turns), wrapping)
            if self.steps(gait, fields, joints):
                result.append(gait)
        return result

    def turns(self, node: Node, gait: str, declared: dict[str, Actuator]) -> dict[str, int] | None:
        """``turns: {ACTUATOR: n}``: whole turns per cycle of continuous actuators."""
        fields = self.mapping(node, f"turns of gait {gait!r}")
        if fields is None:
            return None
        result: dict[str, int] | None = {}
        for key, value in fields.items():
            act = declared.get(key)
            if act is None or not act.continuous:
                why = "not an actuator" if act is None else "not continuous (give it 'continuous: true')"
                self.error(node.keys[key], f"turns of gait {gait!r} names {key!r}, which is {why}"
                                           f"{_suggest(key, declared) if act is None else ''}")
                result = None
                continue
            n = self.integer(value, f"turns of {key} in gait {gait!r}")
            if n == 0:
                self.error(value, f"turns of {key} in gait {gait!r} must be a non-zero whole number "
                                  "(omit it for a crank that swings back and forth)")
                n = None
            if n is None:
                result = None
            elif result is not None:
                result[key] = n
        return result

    def steps(self, gait: Gait, fields: dict[str, Node], joints: list[Joint]) -> bool:
        """Check every actuator's steps between frames (:func:`topo.kinematics.gaits.key_values`)."""
        from topo.kinematics.gaits import StepError, key_values

        kinds = {j.name: j.kind for j in joints}
        ok = True
        for name in gait.frames[0]:
            try:
                key_values(gait, name, revolute=kinds.get(name) is JointKind.R)
            except StepError as exc:
                where = fields["turns"].value[name] if name in gait.turns else fields["frames"].value[exc.frame]
                self.error(where, f"gait {gait.name!r}: {exc}")
                ok = False
        return ok

    def frames(self, node: Node, gait: str, declared: dict[str, Actuator],
               calib: dict[str, ServoCalibration], pair_names: list[str]) -> list[dict[str, float]] | None:
        if not node.is_seq or not node.value:
            self.error(node, f"frames of gait {gait!r} must be a non-empty list of actuator values")
            return None
        names = list(declared) or pair_names
        expected: list[str] | None = list(declared) or None
        frames, ok = [], True
        for index, item in enumerate(node.value):
            where = f"frame {index + 1} of gait {gait!r}"
            self.mark(f"gaits.{gait}.frames.{index}", item)
            fields = self.mapping(item, where)
            if fields is None:
                ok = False
                continue
            frame: dict[str, float] = {}
            for key, value in fields.items():
                key_node = item.keys[key]
                if key not in names:
                    self.error(key_node, f"{where} names {key!r}, which is not an actuator{_suggest(key, names)}")
                    ok = False
                    continue
                number = self.number(value, f"{key} in {where}")
                if number is None:
                    ok = False
                    continue
                act = declared.get(key)
                span = None if act is None or act.full_turn else act.range
                problem = command_problems(key, number, span, calib.get(key), f" in {where}")
                if problem:
                    self.error(value, problem[0][1])
                    ok = False
                    continue
                frame[key] = number
            if expected is None:
                expected = list(fields)
            missing = [n for n in expected if n not in fields]
            if missing:
                self.error(item, f"{where} does not name {', '.join(missing)} (every frame names every actuator)")
                ok = False
            frames.append(frame)
        return frames if ok else None

    def contacts(self, node: Node, gait: str, frames: list | None,
                 point_names: list[str]) -> tuple[tuple[str, ...], ...] | None:
        if not node.is_seq:
            self.error(node, f"contacts of gait {gait!r} must be a list with one list of points per frame")
            return None
        if frames is not None and len(node.value) != len(frames):
            self.error(node, f"contacts of gait {gait!r} has {len(node.value)} entries for {len(frames)} frames")
            return None
        result, ok = [], True
        for index, item in enumerate(node.value):
            if not item.is_seq:
                self.error(item, f"contacts {index + 1} of gait {gait!r} must be a list of point names")
                ok = False
                continue
            names = []
            for entry in item.value:
                text = self.text(entry, f"a contact of gait {gait!r}")
                if text is not None and text not in point_names:
                    self.error(entry, f"contact {text!r} of gait {gait!r} is not a point{_suggest(text, point_names)}")
                    ok = False
                elif text is not None:
                    names.append(text)
            result.append(tuple(names))
        return tuple(result) if ok else None


def _kind(node: Node) -> str:
    value = node.value
    if isinstance(value, dict):
        return "a mapping"
    if isinstance(value, list):
        return f"a list of {len(value)}"
    if value is None:
        return "nothing (null)"
    if isinstance(value, bool):
        return f"the boolean {str(value).lower()}"
    if isinstance(value, str):
        return f"the text {value!r}"
    return f"{value!r}"
