"""Files a careless or hostile author writes: exit 2 with a located message, or a normal analysis.

Each of these crashed ``topo analyze`` with an internal error (exit 1): a
standard tag on a scalar that cannot hold it, nesting deep enough to exhaust
PyYAML's recursive composer, an unpaired surrogate that breaks the output
encoding, and a link whose two pins are drawn at one point (now analyzed).
"""

from __future__ import annotations

import json
import re

import pytest

FOUR_BAR = """\
name: NAME
links: {ground: {}, crank: {}, coupler: {}, rocker: {}}
joints:
  A: {links: [ground, crank], at: [0, 0]}
  B: {links: [crank, coupler], at: [1, 2]}
  C: {links: [coupler, rocker], at: [4, 3]}
  D: {links: [rocker, ground], at: [4, 0]}
"""

LOCATED = re.compile(r"^topo: error: .+\.yaml:(\d+):(\d+): ")


def _refused(run_cli, path, *fragments):
    status, out, err = run_cli("analyze", path)
    assert status == 2, err
    assert out == ""
    lines = err.strip().splitlines()
    assert lines and all(LOCATED.match(line) for line in lines), err
    assert "internal error" not in err and "Traceback" not in err
    for fragment in fragments:
        assert fragment in err
    return lines


def test_tag_on_a_scalar_it_cannot_hold(tmp_path, run_cli):
    path = tmp_path / "tag.yaml"
    path.write_text(FOUR_BAR.replace("name: NAME", "name: !!bool four-bar"))
    (line,) = _refused(run_cli, path, "invalid value 'four-bar': not a bool")
    assert LOCATED.match(line).groups() == ("1", "7")


@pytest.mark.parametrize("style", ["flow", "block"])
def test_deep_nesting_is_refused_at_load(tmp_path, run_cli, style):
    path = tmp_path / "deep.yaml"
    if style == "flow":
        path.write_text(FOUR_BAR.replace("NAME", "deep") + "description: " + "[" * 500 + "]" * 500 + "\n")
    else:
        path.write_text(FOUR_BAR.replace("NAME", "deep") + "description:\n"
                        + "".join("  " * (i + 1) + f"k{i}:\n" for i in range(500)) + "  " * 501 + "v: 1\n")
    (line,) = _refused(run_cli, path, "nested more than 64 levels deep")
    assert int(LOCATED.match(line).group(1)) >= 8  # at the collection that goes too deep


def test_a_mechanism_at_the_nesting_limit_still_loads(tmp_path, run_cli):
    path = tmp_path / "nested.yaml"
    path.write_text(FOUR_BAR.replace("NAME", "nested") + "description: " + "[" * 30 + "]" * 30 + "\n")
    status, out, err = run_cli("analyze", path)
    assert status == 2 and "description" in err  # refused by the schema, not by its depth
    assert "nested more than" not in err


def test_unpaired_surrogate_is_refused(tmp_path, run_cli):
    path = tmp_path / "surrogate.yaml"
    path.write_text(FOUR_BAR.replace("name: NAME", 'name: "\\ud800"'), encoding="utf-8")
    _refused(run_cli, path, "unpaired surrogate")


def test_zero_length_link_is_a_normal_analysis(tmp_path, run_cli):
    """A coupler drawn with both pins at one point: crank and rocker meet there (a rigid
    triangle with the ground) and the coupler only spins about that point (F = 1)."""
    path = tmp_path / "zero.yaml"
    path.write_text(FOUR_BAR.replace("NAME", "zero").replace("at: [4, 3]", "at: [1, 2]")
                    + "actuators: {A: {}}\n")
    status, out, err = run_cli("analyze", path, "--json")
    assert status == 0, err
    report = json.loads(out)
    assert report["dof"] == {"grubler": 1, "poc": 1, "numeric": 1}
    assert not report["driving"]["valid"] and "inactive pair A" in report["driving"]["reason"]
    status, out, err = run_cli("solve", path, "--set", "A=10")
    assert status == 3 and "loop L1" in err and out == ""


def test_r_and_p_pairs_at_one_point_of_a_slider_are_fine(run_cli):
    status, out, err = run_cli("analyze", "slider-crank")  # the slider's pin sits on its slide's point
    assert status == 0, err


def test_actuator_on_a_joint_that_failed_to_load_is_reported_once(tmp_path, run_cli):
    path = tmp_path / "follow-on.yaml"
    path.write_text(FOUR_BAR.replace("NAME", "follow-on").replace("A: {links: [ground, crank], at: [0, 0]}",
                                                                    "A: {links: [ground, crank], at: [0]}")
                    + "actuators: {A: {}}\n")
    lines = _refused(run_cli, path)
    assert not any("is not a joint" in line for line in lines)
    assert any("at of joint 'A'" in line for line in lines), lines


def test_open_chain_and_dangling_link_analyze(tmp_path, run_cli):
    arm = tmp_path / "arm.yaml"
    arm.write_text("name: arm\nlinks: {ground: {}, upper: {}, fore: {}}\njoints:\n"
                   "  S: {links: [ground, upper], at: [0, 0]}\n  E: {links: [upper, fore], at: [2, 0]}\n"
                   "points:\n  hand: {link: fore, at: [3, 1]}\n")
    status, out, err = run_cli("analyze", arm, "--json")
    assert status == 0, err
    report = json.loads(out)
    assert report["loops"] == [] and report["dof"]["numeric"] == 2
    status, out, err = run_cli("solve", arm, "--set", "S=90", "--json")
    assert status == 0, err
    flag = tmp_path / "flag.yaml"
    flag.write_text(FOUR_BAR.replace("NAME", "flag").replace("rocker: {}}", "rocker: {}, flag: {}}")
                    + "  E: {links: [coupler, flag], at: [2, 4]}\n")
    status, out, err = run_cli("analyze", flag, "--json")
    assert status == 0, err
    assert json.loads(out)["dof"]["numeric"] == 2  # the four-bar and the flag turning freely
