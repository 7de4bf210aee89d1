"""The grammar of pyslvs mechanism expressions: a located parser.

pyslvs (and its GUI, Pyslvs-UI) writes a planar mechanism as one
*mechanism expression*: a list of joints, each with its type, an optional
slot angle and colour, its position and the links it connects::

    M[
      J[R, color[Green], P[0.0, 0.0], L[ground, L1]],
      J[R, color[Green], P[12.92, 32.53], L[L1, L2]],
      J[P, A[30.0], color[Green], P[51.38, -12.63], L[ground, L2]],
      J[R, color[Green], P[33.3, 66.95], L[L2]],
    ]

The grammar, as pyslvs's parser reads it: ``M[joint, ...]`` (a trailing
comma allowed), ``J[TYPE, A[angle], color[COLOR], P[x, y], L[link, ...]]``
with ``TYPE`` one of ``R``, ``P`` (a slider: the slot on the first link, the
pin link slides along it without turning), ``RP`` (a pin in a slot: it
slides and turns); ``A[...]`` (degrees, world frame) is the slot angle of
``P`` and ``RP`` joints; ``color[...]`` is a colour name or an RGB triple
``(r, g, b)``; links are names (letters, digits, ``_``), ``ground`` being
the frame. ``#`` starts a comment to the end of the line, ``#[ ... #]`` a
comment over several lines. Every token keeps its line and column, so an
error points at the text at fault. What the joints mean to topo is
:mod:`topo.interchange.pyslvs`.

Examples
--------
>>> joints = parse_expression("M[J[R, P[0, 0], L[ground, L1]], J[R, color[Green], P[1, 0], L[L1]]]")
>>> [(j.kind, j.x, j.y, j.links) for j in joints]
[('R', 0.0, 0.0, ('ground', 'L1')), ('R', 1.0, 0.0, ('L1',))]
>>> parse_expression("M[J[Q, P[0, 0], L[ground]]]", "e")
Traceback (most recent call last):
  ...
topo.errors.MechanismFileError: e:1:5: unknown joint type 'Q': pyslvs joints are R, P or RP
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

from topo.errors import MechanismFileError, Problem

__all__ = ["FRAME", "PyslvsJoint", "parse_expression"]

#: pyslvs's name of the ground link.
FRAME = "ground"

_TOKEN = re.compile(r"""
    (?P<space>\s+)
  | (?P<block>\#\[[\s\S]*?\#\][^\n]*)
  | (?P<comment>\#[^\n]*)
  | (?P<number>[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?)
  | (?P<word>[A-Za-z_][A-Za-z0-9_-]*)
  | (?P<punct>[\[\],()])
""", re.VERBOSE)

_CNAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")


@dataclass(frozen=True, slots=True)
class PyslvsJoint:
    """One joint of a mechanism expression, with where it was written.

    ``at`` is the (line, column) of its ``J``; ``link_at`` those of each link name.
    """

    kind: str
    angle: float | None
    x: float
    y: float
    links: tuple[str, ...]
    at: tuple[int, int]
    link_at: tuple[tuple[int, int], ...]
    color: str | None = None


@dataclass(frozen=True, slots=True)
class _Tok:
    kind: str
    text: str
    line: int
    column: int


def _tokens(text: str, source: str) -> list[_Tok]:
    out = []
    pos, line, start = 0, 1, 0
    while pos < len(text):
        m = _TOKEN.match(text, pos)
        if m is None:
            raise MechanismFileError([Problem(source, line, pos - start + 1,
                                              f"unexpected character {text[pos]!r} in the expression")])
        kind = m.lastgroup or ""
        if kind not in ("space", "block", "comment"):
            out.append(_Tok(kind, m.group(), line, pos - start + 1))
        chunk = m.group()
        if "\n" in chunk:
            line += chunk.count("\n")
            start = pos + chunk.rindex("\n") + 1
        pos = m.end()
    out.append(_Tok("end", "", line, pos - start + 1))
    return out


class _Parser:
    """Recursive descent over pyslvs's expression grammar."""

    def __init__(self, text: str, source: str):
        self.source = source
        self.toks = _tokens(text, source)
        self.i = 0
        self.problems: list[Problem] = []

    def fail(self, tok: _Tok, message: str):
        raise MechanismFileError([Problem(self.source, tok.line, tok.column, message)])

    @property
    def tok(self) -> _Tok:
        return self.toks[self.i]

    def take(self) -> _Tok:
        tok = self.toks[self.i]
        self.i += 1
        return tok

    def expect(self, text: str, what: str) -> _Tok:
        tok = self.tok
        if tok.text != text:
            found = "the end of the expression" if tok.kind == "end" else repr(tok.text)
            self.fail(tok, f"expected {what}, found {found}")
        return self.take()

    def head(self, word: str, what: str) -> _Tok:
        tok = self.expect(word, what)
        self.expect("[", f"'[' after {word!r}")
        return tok

    def number(self, what: str) -> float:
        tok = self.tok
        if tok.kind != "number":
            self.fail(tok, f"expected {what} (a number), found "
                           f"{'the end of the expression' if tok.kind == 'end' else repr(tok.text)}")
        self.take()
        value = float(tok.text)
        if not math.isfinite(value):
            self.fail(tok, f"{what} must be finite")
        return value

    def mechanism(self) -> list[PyslvsJoint]:
        self.head("M", "a mechanism 'M[...]'")
        joints = []
        while self.tok.text != "]":
            joints.append(self.joint())
            if self.tok.text == ",":
                self.take()
            elif self.tok.text != "]":
                self.expect(",", "',' or ']' after a joint")
        self.take()
        if self.tok.kind != "end":
            self.fail(self.tok, f"unexpected {self.tok.text!r} after the mechanism's closing ']'")
        if self.problems:
            raise MechanismFileError(sorted(self.problems, key=lambda p: (p.line, p.column)))
        return joints

    def joint(self) -> PyslvsJoint:
        start = self.head("J", "a joint 'J[...]'")
        type_tok = self.take()
        if type_tok.text not in ("R", "P", "RP"):
            self.fail(type_tok, f"unknown joint type {type_tok.text!r}: pyslvs joints are R, P or RP")
        self.expect(",", "',' after the joint type")
        angle = color = None
        if self.tok.text == "A":
            angle_tok = self.head("A", "an angle")
            angle = self.number("the slot angle")
            self.expect("]", "']' closing the angle")
            self.expect(",", "',' after the angle")
            if type_tok.text == "R":
                self.problems.append(Problem(self.source, angle_tok.line, angle_tok.column,
                                             "an R joint takes no slot angle A[...]"))
        elif type_tok.text != "R":
            self.fail(self.tok, f"a {type_tok.text} joint needs its slot angle A[degrees] after the type")
        if self.tok.text == "color":
            color = self.color()
            self.expect(",", "',' after the colour")
        self.head("P", "the position 'P[x, y]'")
        x = self.number("x")
        self.expect(",", "',' between x and y")
        y = self.number("y")
        self.expect("]", "']' closing the position")
        self.expect(",", "',' after the position")
        self.head("L", "the links 'L[...]'")
        links, link_at = [], []
        while self.tok.text != "]":
            tok = self.take()
            if tok.kind != "word" or not _CNAME.fullmatch(tok.text):
                self.fail(tok, f"expected a link name (letters, digits, '_'), found "
                               f"{'the end of the expression' if tok.kind == 'end' else repr(tok.text)}")
            if tok.text in links:
                self.problems.append(Problem(self.source, tok.line, tok.column,
                                             f"link {tok.text!r} is listed twice on this joint"))
            links.append(tok.text)
            link_at.append((tok.line, tok.column))
            if self.tok.text == ",":
                self.take()
            elif self.tok.text != "]":
                self.expect(",", "',' or ']' after a link name")
        self.take()
        self.expect("]", "']' closing the joint")
        return PyslvsJoint(type_tok.text, angle, x, y, tuple(links), (start.line, start.column),
                           tuple(link_at), color)

    def color(self) -> str:
        self.head("color", "a colour")
        if self.tok.text == "(":
            self.take()
            parts = []
            for k in range(3):
                tok = self.take()
                if tok.kind != "number" or not tok.text.isdigit():
                    self.fail(tok, "expected an RGB value (an integer 0..255)")
                parts.append(tok.text)
                if k < 2:
                    self.expect(",", "',' between RGB values")
            self.expect(")", "')' closing the RGB triple")
            text = f"({', '.join(parts)})"
        else:
            tok = self.take()
            if tok.kind != "word":
                self.fail(tok, "expected a colour name or an RGB triple (r, g, b)")
            text = tok.text
        self.expect("]", "']' closing the colour")
        return text


def parse_expression(text: str, source: str = "<expression>") -> list[PyslvsJoint]:
    """The joints of a pyslvs mechanism expression, in order.

    Raises
    ------
    MechanismFileError
        Located at the offending token (``source:LINE:COL``).
    """
    return _Parser(text, source).mechanism()


# --------------------------------------------------------------------------
