import json

from deixis.cli import main


def test_demo_runs_and_reports(tmp_path, capsys):
    assert main(["demo", "--out", str(tmp_path), "--frames", "60", "--json"]) == 0
    rep = json.loads(capsys.readouterr().out)
    s = rep["summary"]
    assert s["frames"] == 60 and s["episodes"] >= 1
    assert s["episodes_correct_target"] >= 1
    assert s["median_ray_error_deg"]["hand_geometry"] < 15
    assert (tmp_path / "overlay.png").stat().st_size > 1000
    assert (tmp_path / "events.jsonl").stat().st_size > 0
    assert (tmp_path / "ray_errors.png").exists()


def test_demo_bad_frames(capsys, tmp_path):
    assert main(["demo", "--out", str(tmp_path), "--frames", "0"]) == 2
    assert "--frames must be >= 1" in capsys.readouterr().err


def test_no_command_prints_help(capsys):
    assert main([]) == 2
    assert "estimate" in capsys.readouterr().out
