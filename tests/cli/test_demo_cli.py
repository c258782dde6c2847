import json

from deixis.cli import main


def test_demo_runs_and_reports(tmp_path, capsys):
    assert main(["demo", "--out", str(tmp_path), "--frames", "6", "--json"]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert rep["summary"]["frames"] == 6 and rep["summary"]["estimated"] >= 5
    assert (tmp_path / "overlay.png").stat().st_size > 1000


def test_demo_bad_frames(capsys, tmp_path):
    assert main(["demo", "--out", str(tmp_path), "--frames", "0"]) == 2
    assert "--frames must be >= 1" in capsys.readouterr().err


def test_no_command_prints_help(capsys):
    assert main([]) == 2
    assert "estimate" in capsys.readouterr().out
