"""The Analysis object: every derived fact computed once, and the report built from them."""

from __future__ import annotations

import sys
from dataclasses import replace
from pathlib import Path

import pytest

import topo.loops
import topo.structure.mobility
from topo.analysis import Analysis, analyze, assembly_plan
from topo.loader import load
from topo.structure.driving import choose_driving_pairs
from topo.structure.mobility import analyze_mobility

UNDRIVEN = Path(__file__).parent / "data" / "four-bar-undriven.yaml"  # the bundled four-bar, no actuators


@pytest.fixture
def calls(monkeypatch):
    """Count the calls of find_loops, fast_loops and analyze_mobility, wherever they are imported."""
    counts = {"find_loops": 0, "fast_loops": 0, "analyze_mobility": 0}
    originals = {"find_loops": topo.loops.find_loops, "fast_loops": topo.structure.mobility.fast_loops,
                 "analyze_mobility": topo.structure.mobility.analyze_mobility}

    def counting(name):
        def wrapper(*args, **kwargs):
            counts[name] += 1
            return originals[name](*args, **kwargs)
        return wrapper

    wrappers = {name: counting(name) for name in originals}
    for module in [m for name, m in sys.modules.items() if name.split(".")[0] in ("topo", "solvers")]:
        for name, original in originals.items():
            if getattr(module, name, None) is original:
                monkeypatch.setattr(module, name, wrappers[name])
    return counts


@pytest.mark.parametrize("source", ["lizard", UNDRIVEN], ids=["lizard", "undriven"])
def test_analyze_computes_loops_and_mobility_once(calls, source):
    mechanism = load(source)
    # a value no other test has analysed (the analysis cache keys on the value)
    mechanism = replace(mechanism, name=f"counted {mechanism.name}")
    calls.update(dict.fromkeys(calls, 0))  # loading is not analysing
    report = analyze(mechanism)
    assert calls == {"find_loops": 1, "fast_loops": 0, "analyze_mobility": 1}
    assert report["driving"]["valid"] and report["solution"]["solved"]
    assert report["driving"]["source"] == ("declared" if source == "lizard" else "auto")
    # asking again, or planning, computes nothing new
    analyze(mechanism)
    assembly_plan(mechanism).solve({})
    assert calls == {"find_loops": 1, "fast_loops": 0, "analyze_mobility": 1}


def test_planning_a_declared_mechanism_needs_no_mobility(lizard, calls):
    mechanism = replace(lizard, name="planned lizard")
    calls.update(dict.fromkeys(calls, 0))
    Analysis(mechanism).plan()
    assert calls == {"find_loops": 1, "fast_loops": 0, "analyze_mobility": 0}


def test_the_chosen_actuators_are_the_reported_driving_pairs():
    mechanism = load(UNDRIVEN)
    analysis = Analysis.of(mechanism)
    assert analysis.driving_pairs == choose_driving_pairs(mechanism, analyze_mobility(mechanism, analysis.loops))
    reported = tuple(analyze(mechanism)["driving"]["joints"])
    assert assembly_plan(mechanism).actuators == analysis.driving_pairs == reported


def test_one_analysis_per_mechanism_and_it_is_read_only():
    mechanism = load("five-bar")
    analysis = Analysis.of(mechanism)
    assert Analysis.of(mechanism) is analysis
    # equal mechanisms (the same file loaded twice) are one value, with one analysis; another is another
    assert Analysis.of(load("five-bar")) is analysis
    assert Analysis.of(replace(mechanism, name="other")) is not analysis
    assert analysis.plan() is assembly_plan(mechanism) and analysis.plan("newton") is not analysis.plan()
    with pytest.raises(AttributeError, match="read-only"):
        analysis.loops = ()
    # the report handed out is a copy: editing it leaves the analysis as it was
    report = analyze(mechanism)
    report["warnings"].append("edited")
    assert "edited" not in analyze(mechanism)["warnings"]


def test_the_report_agrees_with_the_derived_objects(lizard):
    analysis = Analysis(lizard)
    report = analysis.report
    assert report["counts"]["loops"] == len(analysis.loops)
    assert report["dof"]["numeric"] == analysis.mobility.dof == 4
    assert report["dof"]["poc"] == analysis.poc.dof == 4
    assert report["kappa"]["value"] == analysis.coupling.kappa == 0
    assert report["driving"]["joints"] == list(analysis.driving.joints) == ["R1", "R5", "R11", "R12"]


def test_mechanisms_with_gaits_are_hashable_values(lizard):
    assert lizard.gaits and hash(lizard) == hash(load("lizard")) and lizard == load("lizard")
    walk = lizard.gait("walk")
    assert replace(lizard, gaits=(replace(walk, period=3.0),)) != lizard
    assert {lizard: 1}[load("lizard")] == 1
