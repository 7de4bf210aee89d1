"""``topo simulate``: the physics check on the command line (spec sections 2 and 4)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from topo.analysis import assembly_plan
from topo.loader import load

CASES = Path(__file__).parent / "data" / "cases"
FIVE_BAR_WITH_GAITS = (CASES / "five-bar-gaits.yaml").read_text(encoding="utf-8")


@pytest.fixture
def gaits_file(tmp_path):
    path = tmp_path / "five-bar-gaits.yaml"
    path.write_text(FIVE_BAR_WITH_GAITS)
    return path


def test_json_report_has_the_contract_keys(run_cli):
    status, out, err = run_cli("simulate", "five-bar", "--json")
    assert status == 0 and err == ""
    data = json.loads(out)
    for key in ("poses", "max_deviation", "scale", "relative", "tolerance", "per_pose"):
        assert key in data
    assert data["poses"] == len(data["per_pose"]) >= 8
    assert data["relative"] == pytest.approx(data["max_deviation"] / data["scale"])
    assert data["relative"] <= 1e-6
    assert data["tolerance"] == pytest.approx(1e-6 * data["scale"])
    # scale: diagonal of the bounding box of the reference joints and points
    m = load("five-bar")
    xy = [m.pin_position(p) for p in m.pins] + [p.at for p in m.points]
    xs, ys = zip(*xy, strict=True)
    assert data["scale"] == pytest.approx(((max(xs) - min(xs)) ** 2 + (max(ys) - min(ys)) ** 2) ** 0.5)
    first = data["per_pose"][0]
    assert first["inputs"] == pytest.approx(assembly_plan(m).reference_inputs)
    names = set(m.pins) | {p.name for p in m.points}
    for pose in data["per_pose"]:
        assert set(pose) >= {"inputs", "max_deviation", "worst"}
        assert pose["worst"] in names
        assert set(pose["inputs"]) == {"A", "E"}
    assert max(p["max_deviation"] for p in data["per_pose"]) == data["max_deviation"]


def test_text_report_prints_the_tolerance(run_cli):
    status, out, err = run_cli("simulate", "lizard")
    assert status == 0 and err == ""
    assert "tolerance" in out and "1e-06 of the size: passed" in out
    assert out.count("\n") > 10  # one line per pose


def test_deviation_above_the_tolerance_exits_5_with_the_report(run_cli):
    # round-off (about 1e-15 of the size) is above a tolerance of 1e-20
    status, out, err = run_cli("simulate", "five-bar", "--tolerance", "1e-20", "--json")
    assert status == 5
    data = json.loads(out)  # the report is still printed
    assert data["relative"] > 1e-20 and data["passed"] is False
    assert err.startswith("topo: error: physics check failed")


@pytest.mark.slow
def test_gait_reports_tracking_and_speed(run_cli):
    status, out, err = run_cli("simulate", "lizard", "--gait", "walk", "--poses", "2")
    assert status == 0, err
    assert "tracking error" in out and "faster than real time" in out
    status, out, _ = run_cli("simulate", "lizard", "--gait", "walk", "--poses", "2", "--json")
    gait = json.loads(out)["gait"]
    assert gait["steps"] == 480 and gait["sim_time"] == pytest.approx(2.0)
    assert 0 < gait["max_tracking"] < 0.01 * json.loads(out)["scale"]
    assert gait["real_time_factor"] > 0 and gait["final_deviation"] < 1e-9


def test_unknown_gait_is_a_usage_error(run_cli):
    status, out, err = run_cli("simulate", "lizard", "--gait", "run")
    assert status == 2 and out == ""
    assert "no gait 'run'" in err and "walk" in err


def test_unreachable_gait_names_frame_and_loop(run_cli, gaits_file):
    status, out, err = run_cli("simulate", str(gaits_file), "--gait", "reach", "--poses", "1")
    assert status == 3 and out == ""
    assert "frame" in err and "L1" in err
    status, _, err = run_cli("simulate", str(gaits_file), "--gait", "nod", "--poses", "1")
    assert status == 0, err


@pytest.mark.slow
def test_plot_writes_a_png(run_cli, tmp_path):
    out_png = tmp_path / "check.png"
    status, out, err = run_cli("simulate", "five-bar", "--poses", "4", "--plot", out_png)
    assert status == 0, err
    data = out_png.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000
    assert str(out_png) in out


def test_plot_into_a_missing_folder_is_refused_before_work(run_cli, tmp_path):
    status, out, err = run_cli("simulate", "five-bar", "--plot", tmp_path / "nope" / "x.png")
    assert status == 2 and out == "" and "does not exist" in err
    status, _, err = run_cli("simulate", "five-bar", "--plot", tmp_path / "x.gif")
    assert status == 2 and ".png" in err


def test_servo_driver_on_the_command_line(run_cli):
    status, out, err = run_cli("simulate", "five-bar", "--driver", "servo", "--poses", "3", "--json")
    assert status == 0, err
    data = json.loads(out)
    assert data["driver"] == "servo" and data["relative"] <= 1e-6


def test_bad_arguments(run_cli):
    assert run_cli("simulate", "five-bar", "--poses", "0")[0] == 2
    assert run_cli("simulate", "five-bar", "--tolerance", "-1")[0] == 2
    assert run_cli("simulate", "five-bar", "--dt", "0")[0] == 2
    assert run_cli("simulate", "five-bar", "--driver", "magic")[0] == 2
    assert run_cli("simulate", "no-such-mechanism")[0] == 2


def test_same_numbers_on_every_run(run_cli):
    runs = [json.loads(run_cli("simulate", "lizard", "--json", "--poses", "4")[1]) for _ in range(2)]
    assert runs[0] == runs[1]


@pytest.mark.parametrize("args, message", [
    (("simulate", "lizard", "--gait", "walk", "--cycles", "100000000"),
     "100000000 cycles of gait 'walk' (2 s) at --dt 0.00416667 are 4.8e+10 simulation steps, over the limit"),
    (("simulate", "lizard", "--poses", "1000000"), "--poses must be in 1..1000"),
    (("simulate", "lizard", "--gait", "walk", "--walk", "--cycles", "10000000"), "4.8e+09 simulation steps"),
    (("animate", "lizard", "--gait", "walk", "--walk", "--cycles", "1000", "--out", "x.gif"),
     "24,000 frames, over the limit of 2,400"),
    (("animate", "lizard", "--gait", "walk", "--physics", "--dt", "1e-9", "--out", "x.gif"),
     "2e+09 simulation steps"),
    (("animate", "lizard", "--gait", "walk", "--frames", "100000", "--out", "x.gif"), "--frames must be between"),
])
def test_absurd_simulations_are_refused_at_once(run_cli, tmp_path, monkeypatch, args, message):
    monkeypatch.chdir(tmp_path)
    status, out, err = run_cli(*args)
    assert (status, out) == (2, "") and message in err
    assert ("h at 1,500 steps/s" in err) == ("simulation steps" in message)   # the estimate of the time
    assert list(tmp_path.iterdir()) == []
