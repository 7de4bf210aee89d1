"""Gaits from Cartesian foot paths (topo gait --foot) through inverse kinematics."""

from __future__ import annotations

import numpy as np
import pytest

import topo
from topo.analysis import assembly_plan
from topo.cli import main
from topo.errors import UsageError
from topo.kinematics.footpaths import shape_points


def _foot_positions(path, gait_name, feet):
    mechanism = topo.load(path)
    gait = mechanism.gait(gait_name)
    plan = assembly_plan(mechanism)
    sol = plan.solve({a: [f[a] for f in gait.frames] for a in plan.actuators})
    assert sol.reachable.all()
    return {f: (sol.points[f] if f in sol.points else sol.joints[f]) for f in feet}, gait


@pytest.mark.slow
def test_lizard_ellipses_become_key_frames_that_put_the_feet_on_them(tmp_path, capsys):
    out = tmp_path / "lizard.yaml"
    argv = ["gait", "lizard", "--name", "stroke", "--out", str(out), "--frames", "8", "--contacts", "diagonal",
            "--foot", "foot_fl=ellipse:-4.8,0,0.15,0.5", "--foot", "foot_fr=ellipse:4.8,0,0.15,0.5,180"]
    assert main(argv) == 0
    assert "8 frames" in capsys.readouterr().out
    feet, gait = _foot_positions(out, "stroke", ["foot_fl", "foot_fr"])
    assert np.allclose(feet["foot_fl"], shape_points("ellipse:-4.8,0,0.15,0.5", 8), atol=1e-5)
    assert np.allclose(feet["foot_fr"], shape_points("ellipse:4.8,0,0.15,0.5,180", 8), atol=1e-5)
    assert gait.contacts[0] == ("foot_fl", "foot_rr")


def test_csv_path_and_full_crank_turn(tmp_path, capsys):
    angles = np.radians(np.arange(0, 360, 30))
    csv = tmp_path / "crank.csv"
    csv.write_text("x,y\n" + "".join(f"{float(1.5 * np.cos(a))!r},{float(1.5 * np.sin(a))!r}\n" for a in angles))
    out = tmp_path / "four.yaml"
    assert main(["gait", "four-bar", "--name", "turn", "--out", str(out), "--foot", f"B={csv}"]) == 0
    capsys.readouterr()
    feet, gait = _foot_positions(out, "turn", ["B"])
    assert len(gait.frames) == 12
    assert np.allclose(feet["B"], np.column_stack([1.5 * np.cos(angles), 1.5 * np.sin(angles)]), atol=1e-5)
    assert [f["A"] for f in gait.frames][:4] == pytest.approx([0.0, 30.0, 60.0, 90.0], abs=1e-6)


def test_line_goes_out_and_back():
    points = shape_points("line:0,0,3,6", 6)
    assert np.allclose(points, [[0, 0], [1, 2], [2, 4], [3, 6], [2, 4], [1, 2]], atol=1e-12)


@pytest.mark.slow
def test_bad_foot_paths_are_refused(tmp_path, capsys):
    base = ["gait", "lizard", "--name", "s", "--out", str(tmp_path / "x.yaml")]
    for bad in (["--foot", "foot_fl=circle:0,0,1"], ["--foot", "foot_fl=ellipse:1,2"],
                ["--foot", "nofoot=line:0,0,1,1"], ["--foot", "foot_fl"],
                ["--foot", "foot_fl=line:0,0,1,1", "--amplitude", "R1=5"],
                ["--foot", f"foot_fl={tmp_path / 'missing.csv'}"]):
        assert main(base + bad) == 2, bad
        captured = capsys.readouterr()
        assert captured.out == "" and captured.err.startswith("topo: error:")
    assert main(base + ["--foot", "foot_fl=ellipse:-4.8,0,3,3"]) == 3          # far out of reach
    captured = capsys.readouterr()
    assert "frame" in captured.err and "residual" in captured.err
    assert not (tmp_path / "x.yaml").exists()                                   # nothing written
    with pytest.raises(UsageError):
        shape_points(str(tmp_path / "x.csv"), 4)
