"""Repeated legs: include: of a leg file, the same model as the one written out link by link."""

import json
from pathlib import Path

import numpy as np
import pytest
from conftest import run_in_process

from topo.analysis import assembly_plan
from topo.errors import MechanismFileError
from topo.loader import load, load_text

DATA = Path(__file__).parent / "data" / "include"


topo_cli = run_in_process  # main() in-process; tests/test_cli.py runs the real console script


def analysis(path):
    out = topo_cli("analyze", str(path), "--json")
    assert out.returncode == 0, out.stderr
    report = json.loads(out.stdout)
    report.pop("file")
    return report


def test_an_included_leg_is_the_written_out_leg():
    included, written = load(DATA / "two-legs.yaml"), load(DATA / "two-legs-written.yaml")
    assert included.links == written.links
    assert included.points == written.points
    assert [(j.name, j.kind, j.links, j.pin) for j in included.joints] == \
        [(j.name, j.kind, j.links, j.pin) for j in written.joints]
    assert np.allclose([j.at for j in included.joints], [j.at for j in written.joints], atol=1e-12)
    assert analysis(DATA / "two-legs.yaml") == analysis(DATA / "two-legs-written.yaml")


def test_set_redraws_the_leg_at_other_actuator_values(tmp_path):
    leg = load(DATA / "leg.yaml")
    sol = assembly_plan(leg).solve({"A": np.array([150.0])})
    text = f"""\
name: posed
units: cm
links: {{ground: {{}}}}
include:
  - {{file: {DATA / 'leg.yaml'}, prefix: p_, links: {{ground: ground}}, set: {{A: 150}}, rotate: 90,
     offset: [1, 2]}}
joints: {{}}
"""
    m = load_text(text.replace("joints: {}\n", ""), str(tmp_path / "posed.yaml"))  # no joints of its own
    for pin in ("A", "B", "C", "D"):
        x, y = sol.joints[pin][0]
        assert m.pin_position(f"p_{pin}") == pytest.approx((1.0 - y, 2.0 + x), abs=1e-12)  # rotated, moved
    x, y = sol.points["foot"][0]
    assert m.point("p_foot").at == pytest.approx((1.0 - y, 2.0 + x), abs=1e-12)
    # the re-drawn leg is the same linkage: driven to 150 it sits where it was drawn
    plan = assembly_plan(m)
    here = plan.solve({"p_A": np.array([plan.reference_inputs["p_A"]])})
    assert np.allclose(here.points["p_foot"][0], m.point("p_foot").at, atol=1e-9)


def test_strandbeest_is_six_jansen_legs_on_one_crank():
    m = load("strandbeest")
    leg = load("jansen-leg")
    assert len(m.links) == 2 + 6 * (len(leg.links) - 2)
    crank_pins = [p for p in m.link_pins("crank") if p != "O"]
    assert crank_pins == ["r0.A", "r1.A", "r2.A"]  # the mirrored legs share their partner's crank pin
    assert m.pin_links("r0.A") == ("crank", "r0.bar_j", "r0.bar_k", "f0.bar_j", "f0.bar_k")
    assert m.pin_links("r0.B") == ("frame", "r0.triangle_bde", "r0.bar_c", "r1.triangle_bde", "r1.bar_c",
                                   "r2.triangle_bde", "r2.bar_c")  # one pivot for the legs behind the crank
    # placed and mirrored legs keep every length of the leg (pins O, A and B merged onto shared ones)
    for prefix, pivot in (("r1.", "r0.B"), ("f1.", "f0.B")):
        def here(pin, prefix=prefix, pivot=pivot):
            return {"O": "O", "A": "r1.A", "B": pivot}.get(pin, prefix + pin)

        for link in leg.links:
            pins = leg.link_pins(link.name)
            for i, a in enumerate(pins):
                for b in pins[:i]:
                    d_leg = np.subtract(leg.pin_position(a), leg.pin_position(b))
                    d_m = np.subtract(m.pin_position(here(a)), m.pin_position(here(b)))
                    assert np.hypot(*d_m) == pytest.approx(np.hypot(*d_leg), abs=1e-9), (prefix, a, b)
    report = analysis("strandbeest")
    assert report["dof"]["grubler"] == report["dof"]["poc"] == report["dof"]["numeric"] == 1


@pytest.mark.parametrize("entry, where, words", [
    ("{file: leg.yaml, prefix: l., links: {ground: body, crank: crank}}", "body.yaml:5:",
     "pin 'A' of"),
    ("{file: leg.yaml, prefix: l., links: {ground: body, crankk: crank}, pins: {A: O}}", "body.yaml:5:",
     "'crankk' is not a link of"),
    ("{file: leg.yaml, prefix: l., links: {ground: body, crank: crank}, pins: {A: P}}", "body.yaml:5:",
     "'P' is not a joint of this file"),
    ("{file: leg.yaml, prefix: l., links: {ground: body, crank: crank}, pins: {A: O}, offset: [1, 0]}",
     "body.yaml:5:", "they must coincide"),
    ("{file: nowhere.yaml, prefix: l.}", "body.yaml:5:", "no such file"),
    ("{file: broken-leg.yaml, prefix: l.}", "broken-leg.yaml:6:", "unknown link 'couplr'"),
    ("{file: body.yaml, prefix: l.}", "body.yaml:5:", "includes itself"),
    ("{file: leg.yaml, prefix: l., links: {ground: body}, mirror: z}", "body.yaml:5:", "mirror of include 1"),
    ("{file: leg.yaml, prefix: l., links: {ground: body}, set: {A: [1]}}", "body.yaml:5:", "must be a number"),
    ("{file: leg.yaml, prefix: '', links: {ground: body}}", "body.yaml:5:", "must be non-empty"),
    ("{file: leg.yaml, prefix: l., links: {ground: body}, scale: 2}", "body.yaml:5:", "unknown key 'scale'"),
])
def test_bad_includes_are_located_in_the_right_file(tmp_path, entry, where, words):
    for name in ("leg.yaml", "broken-leg.yaml"):
        (tmp_path / name).write_text((DATA / name).read_text())
    body = tmp_path / "body.yaml"
    body.write_text(f"name: body\nunits: cm\nground: body\nlinks: {{body: {{}}, crank: {{}}}}\ninclude: [{entry}]\n"
                    "joints:\n  O: {links: [body, crank], at: [0, 0]}\n")
    with pytest.raises(MechanismFileError) as info:
        load(body)
    messages = [str(p) for p in info.value.problems]
    assert any(where in m and words in m for m in messages), messages
    out = topo_cli("analyze", str(body))
    assert out.returncode == 2 and out.stdout == "" and "Traceback" not in out.stderr
