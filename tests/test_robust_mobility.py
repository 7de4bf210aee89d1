"""Numeric DOF at singular drawings: only distinct assembled poses count (issue: stretched linkages).

A fully stretched four-bar or five-bar is rigid, yet its loop-closure
Jacobian loses rank at the drawn pose, and Gauss-Newton from a step along the
lost directions converges back to a hair from the drawing, where the rank is
full. Such a pose is not a distinct assembled pose: the numeric DOF is then
undecided (null, with a warning), never a false mobility. The reference here
is the independent body-twist rank of :mod:`corpus`, not topo's code.
"""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml
from corpus import independent_mobility

from topo.analysis import analyze
from topo.loader import load
from topo.structure.dof import numeric_dof
from topo.structure.mobility import analyze_mobility

DATA = Path(__file__).parent / "data"


@pytest.mark.slow
@pytest.mark.parametrize("name", ["stretched-four-bar", "stretched-five-bar"])
def test_stretched_linkage_is_not_reported_mobile(name):
    path = DATA / f"{name}.yaml"
    dof, decided, drawn = independent_mobility(yaml.safe_load(path.read_text()))
    assert not decided and drawn >= 2  # rigid: it moves only instantaneously
    report = analyze(load(path))
    assert report["dof"]["numeric"] is None
    assert any("could not be decided at this pose" in w and "pins in line" in w for w in report["warnings"])
    assert not any("at nearby assembled poses" in w for w in report["warnings"])
    mob = analyze_mobility(load(path))
    assert not mob.decided and len(mob.poses) == 1
    assert numeric_dof(load(path)) is None


def test_folded_change_point_four_bar_is_mobile():
    path = DATA / "folded-four-bar.yaml"
    dof, decided, _ = independent_mobility(yaml.safe_load(path.read_text()))
    assert decided and dof == 1
    report = analyze(load(path))
    assert report["dof"]["numeric"] == 1
    assert any("the reference pose is singular" in w for w in report["warnings"])


def test_text_report_says_undecided(run_cli):
    status, out, err = run_cli("analyze", DATA / "stretched-four-bar.yaml")
    assert status == 0, err
    assert "Jacobian rank  j - rank = undecided at this pose" in out
