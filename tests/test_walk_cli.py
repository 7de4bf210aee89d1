"""``topo simulate --walk`` and ``topo animate --walk`` on the command line."""

from __future__ import annotations

import json

import numpy as np
import pytest
from PIL import Image


@pytest.mark.slow
def test_walk_report_json(run_cli):
    status, out, err = run_cli("simulate", "lizard", "--gait", "walk", "--walk", "--json")
    assert status == 0 and err == ""
    report = json.loads(out)
    for key in ("distance_per_cycle", "lateral_per_cycle", "drift_per_cycle", "slip_per_cycle", "slip_per_foot",
                "per_cycle", "floor", "body", "criteria", "passed", "cycles", "averaged_over"):
        assert key in report
    assert report["cycles"] == 6 and report["passed"] is True
    assert report["distance_per_cycle"] >= report["criteria"]["min_distance"] == 1.5
    assert abs(report["drift_per_cycle"]) < report["criteria"]["max_drift"] == 5.0
    assert set(report["slip_per_foot"]) == {"foot_fl", "foot_fr", "foot_rl", "foot_rr"}


@pytest.mark.slow
def test_walk_report_text_prints_the_floor_defaults(run_cli):
    status, out, err = run_cli("simulate", "lizard", "--gait", "walk", "--walk", "--cycles", "3")
    assert status == 0, err
    assert "friction 0.5, mass 0.25 kg, gravity 9.81 m/s^2" in out
    assert "body length 6 cm" in out and "averaged over cycles 2-3" in out
    assert out.rstrip().endswith("passed")
    assert len([line for line in out.splitlines() if line.strip()[:1].isdigit()]) == 3   # one row per cycle


@pytest.mark.slow
def test_missed_criteria_exit_5_with_the_report(run_cli):
    status, out, err = run_cli("simulate", "lizard", "--gait", "walk", "--walk", "--cycles", "2",
                               "--min-distance", "50", "--max-drift", "1e-9")
    assert status == 5
    assert "FAILED" in out
    lines = err.splitlines()
    assert len(lines) == 2
    assert "less than 50 cm" in lines[0] and "not under 1e-09" in lines[1]
    # the body length sets the default distance
    status, out, err = run_cli("simulate", "lizard", "--gait", "walk", "--walk", "--cycles", "2",
                               "--body-length", "40", "--json")
    assert status == 5 and json.loads(out)["criteria"]["min_distance"] == 10.0
    assert "a quarter of the body length 40 cm" in err


def test_walk_options_are_checked(run_cli, tmp_path):
    for argv, message in [
        (("--walk",), "--walk needs --gait NAME"),
        (("--gait", "walk", "--min-distance", "1"), "--min-distance goes with --walk"),
        (("--gait", "walk", "--walk", "--driver", "kinematic"), "drop --driver kinematic"),
        (("--gait", "walk", "--walk", "--friction", "0"), "friction must be a positive number"),
        (("--gait", "walk", "--walk", "--cycles", "1"), "at least 2 cycles"),
        (("--gait", "walk", "--walk", "--max-drift", "-1"), "--max-drift must be a positive"),
        (("--gait", "walk", "--walk", "--plot", tmp_path / "missing" / "p.png"), "does not exist"),
    ]:
        status, out, err = run_cli("simulate", "lizard", *argv)
        assert (status, out) == (2, ""), argv
        assert message in err, (argv, err)


def test_a_gait_without_contacts_cannot_walk(run_cli, tmp_path):
    path = tmp_path / "lizard.yaml"
    status, _, err = run_cli("gait", "lizard", "--name", "sway", "--contacts", "none", "--out", path)
    assert status == 0, err
    status, out, err = run_cli("simulate", path, "--gait", "sway", "--walk")
    assert (status, out) == (2, "")
    assert "has no contacts" in err


@pytest.mark.slow
def test_walk_plot(run_cli, tmp_path):
    png = tmp_path / "walk.png"
    status, out, err = run_cli("simulate", "lizard", "--gait", "walk", "--walk", "--cycles", "2", "--plot", png)
    assert status == 0, err
    assert out.rstrip().endswith(f"wrote {png}")
    with Image.open(png) as im:
        assert im.format == "PNG" and im.size[0] > 400


@pytest.mark.slow
def test_walk_gif(run_cli, tmp_path):
    gif = tmp_path / "walk.gif"
    status, out, err = run_cli("animate", "lizard", "--gait", "walk", "--walk", "--cycles", "2", "--frames", "6",
                               "--out", gif)
    assert status == 0, err
    assert "13 frames, 2 cycles of gait walk walking on the floor" in out
    with Image.open(gif) as im:
        frames = []
        for i in range(im.n_frames):
            im.seek(i)
            frames.append(np.asarray(im.convert("RGB"), dtype=np.int16))
    assert len(frames) == 13
    assert np.abs(frames[-1] - frames[0]).sum() > 0
    for argv, message in [(("--physics",), "drop --physics"), (("--cycles", "3"), "--cycles goes with --walk")]:
        extra = () if "--cycles" in argv else ("--walk",)
        status, out, err = run_cli("animate", "lizard", "--gait", "walk", "--out", gif, *extra, *argv)
        assert (status, out) == (2, "") and message in err
