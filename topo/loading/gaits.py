"""The ``gaits:`` section of a mechanism file: named cycles of actuator frames.

A gait is a period and a list of frames, each naming every actuator's value
(checked against its range and servo like any command,
:func:`topo.model.command_problems`), with optional ``contacts`` (the
points on the floor in each frame) and ``turns`` (whole turns per cycle of
continuous actuators). The steps between frames are checked as they will be
interpolated (:func:`topo.kinematics.gaits.key_values`).
"""

from __future__ import annotations

from types import MappingProxyType

from topo.kinematics.gaits import StepError, key_values
from topo.loading.fields import FileChecker, fmt, key_node, suggest
from topo.model import Actuator, Frame, Gait, Joint, JointKind, Point, ServoCalibration, command_problems
from topo.yamlsource import Node

GAIT_KEYS = ("period", "frames", "contacts", "turns")


class GaitChecks(FileChecker):
    """The ``gaits`` section."""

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
            self.mark(f"gaits.{name}", key_node(node, name))
            self.name(key_node(node, name), name, "gait")
            fields = self.mapping(value, f"gait {name!r}", GAIT_KEYS, required=("period", "frames"))
            if fields is None or "period" not in fields or "frames" not in fields:
                continue
            period = self.number(fields["period"], f"period of gait {name!r}")
            if period is not None and period <= 0:
                self.error(fields["period"], f"period of gait {name!r} must be positive, found {fmt(period)}")
                period = None
            frames = self.frames(fields["frames"], name, declared, calib, pair_names)
            contacts = None
            if "contacts" in fields:
                contacts = self.contacts(fields["contacts"], name, frames, point_names)
            turns = self.turns(fields["turns"], name, declared) if "turns" in fields else {}
            if period is None or frames is None or turns is None or (contacts is None and "contacts" in fields):
                continue
            wrapping = frozenset(a.joint for a in actuators if a.full_turn)
            gait = Gait(name, period, tuple(Frame(f) for f in frames), contacts,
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
                self.error(key_node(node, key), f"turns of gait {gait!r} names {key!r}, which is {why}"
                                           f"{suggest(key, declared) if act is None else ''}")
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
                key_at = key_node(item, key)
                if key not in names:
                    self.error(key_at, f"{where} names {key!r}, which is not an actuator{suggest(key, names)}")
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

    def contacts(self, node: Node, gait: str, frames: list[dict[str, float]] | None,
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
                    self.error(entry, f"contact {text!r} of gait {gait!r} is not a point{suggest(text, point_names)}")
                    ok = False
                elif text is not None:
                    names.append(text)
            result.append(tuple(names))
        return tuple(result) if ok else None
