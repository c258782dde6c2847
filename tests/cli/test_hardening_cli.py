"""First use and robustness of the command line (issue 13): global flags anywhere, help with
defaults, the top-level handler, one bad frame never stopping a run, and small fixes."""

from __future__ import annotations

import json

import cv2
import numpy as np
import pytest

import deixis.cli as cli
from deixis.cli import dumps, main

from ..catalog_hardening import CAM, folder, png_header


def test_version_and_debug_anywhere(capsys):
    assert main(["--version"]) == 0 and capsys.readouterr().out.startswith("deixis 0.")
    assert main(["run", "synth", "--frames", "-1", "--debug"]) == 2
    err = capsys.readouterr().err
    assert "Traceback" in err and "--frames must be >= 1" in err  # --debug after the command works


def test_help_shows_defaults(capsys):
    for args, want in ((["demo", "--help"], "(default: 2024)"), (["batch", "--help"], "--workers"),
                       (["run", "--help"], "(default: 8765)"), (["estimate", "--help"], "keypoint_line"),
                       (["run", "--help"], "(default: mediapipe; synth: truth"),
                       (["run", "--help"], "(default: fused,shoulder_wrist,hand_geometry,index_finger;"),
                       (["run", "--help"], "hand direction method: keypoint_refined (default)")):
        with pytest.raises(SystemExit):
            cli.build_parser().parse_args(args)
        assert want in " ".join(capsys.readouterr().out.split())  # argparse wraps lines


def test_internal_errors_exit_1_with_a_debug_note(monkeypatch, capsys):
    def boom(args):
        raise AttributeError("'NoneType' object has no attribute 'shape'")

    run, build, text = cli._COMMANDS["synth"]
    monkeypatch.setitem(cli._COMMANDS, "synth", (boom, build, text))
    assert main(["synth", "x"]) == 1
    err = capsys.readouterr().err
    assert "internal error (AttributeError)" in err and "rerun with --debug" in err and "Traceback" not in err
    for exc, code in ((RecursionError("deep"), 2), (MemoryError(), 2), (OverflowError("big"), 2),
                      (cv2.error("bad"), 2), (KeyError("k"), 1), (OSError(28, "No space left on device"), 1)):
        def raise_it(args, exc=exc):
            raise exc
        monkeypatch.setitem(cli._COMMANDS, "synth", (raise_it, build, text))
        assert main(["synth", "x"]) == code, exc
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "Traceback" not in err


def test_a_missing_extra_exits_2_naming_what_to_install(monkeypatch, capsys):
    from deixis._deps import require

    def needs_it(args):
        require("deixis_no_such_module", "train", package="torch")

    run, build, text = cli._COMMANDS["synth"]
    monkeypatch.setitem(cli._COMMANDS, "synth", (needs_it, build, text))
    assert main(["synth", "x"]) == 2
    err = capsys.readouterr().err
    assert "missing extra" in err and "pip install 'deixis[train]'" in err and "--debug" not in err


def test_one_header_bomb_frame_is_skipped_and_the_run_goes_on(tmp_path, capsys):
    f = folder(tmp_path, frames=3)
    (f / "color" / "f1.png").write_bytes(png_header(100_000, 100_000))
    assert main(["run", str(f), "--quiet", "--detector", "mediapipe"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("3 frames") and "1 dropped" in out


def test_symlinked_frames_are_dropped_unless_followed(tmp_path, capsys):
    f = folder(tmp_path, frames=2)
    outside = tmp_path / "outside.png"
    cv2.imwrite(str(outside), np.zeros((48, 64, 3), np.uint8))
    (f / "color" / "f1.png").unlink()
    (f / "color" / "f1.png").symlink_to(outside)
    assert main(["run", str(f), "--quiet", "--detector", "mediapipe"]) == 0
    assert "1 dropped" in capsys.readouterr().out
    assert main(["run", str(f), "--quiet", "--detector", "mediapipe", "--follow-symlinks"]) == 0
    assert "0 dropped" in capsys.readouterr().out


def test_a_bad_person_box_fails_one_sample_not_the_run(tmp_path, capsys):
    from deixis.synth.dataset import write_synth_dataset

    write_synth_dataset(tmp_path / "ds", count=5, seed=5)
    meta = sorted((tmp_path / "ds" / "meta").glob("*.json"))[0]
    m = json.loads(meta.read_text())
    m["person_box"] = [10, 10, "wide", 5]
    meta.write_text(json.dumps(m))
    assert main(["eval", str(tmp_path / "ds"), "--json", str(tmp_path / "r.json")]) == 0
    rep = json.loads((tmp_path / "r.json").read_text())
    bad = [s for s in rep["samples"] if s["status"] == "failed"]
    assert len(bad) == 1 and "person_box must be" in bad[0]["reason"]
    capsys.readouterr()
    assert main(["run", str(tmp_path / "ds"), "--quiet", "--detector", "truth", "--gesture", "truth"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("5 frames") and "1 dropped" in out
    assert "0 episode(s)" in out  # stills: no episode joins unrelated samples


def test_synth_writes_its_camera_with_the_range_encoding(tmp_path, capsys):
    assert main(["synth", str(tmp_path / "s"), "--count", "1"]) == 0
    cam = json.loads((tmp_path / "s" / "camera.json").read_text())
    assert cam["depth_encoding"] == "range" and "depth_encoding: range" in capsys.readouterr().out


def test_summary_counts_frames_not_the_closing_result(capsys):
    assert main(["run", "synth", "--frames", "40", "--quiet", "--ray-models", "shoulder_wrist"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("40 frames") and "None" not in out


def test_demo_refuses_a_users_files_but_reruns_into_its_own(tmp_path, capsys):
    from deixis.cli.demo import _only_demo

    (tmp_path / "events.jsonl").write_text("{}\n")
    (tmp_path / "scene.yaml").write_text("planes: []\n")
    assert _only_demo(tmp_path)
    (tmp_path / "notes.txt").write_text("mine")
    assert not _only_demo(tmp_path)
    assert main(["demo", "--out", str(tmp_path), "--frames", "1"]) == 2
    assert (tmp_path / "notes.txt").read_text() == "mine"


def test_json_output_never_holds_nan():
    text = dumps({"direction": np.array([np.nan, 1.0, np.inf]), "t": float("-inf")})
    assert json.loads(text) == {"direction": [None, 1.0, None], "t": None}


def test_scene_loading_is_linear_and_huge_normals_are_scaled(tmp_path):
    from deixis.io.scenes import load_scene
    from deixis.targets import scene_from_dict

    n = 20_000
    text = "targets:\n" + "".join(f"  - {{id: t{i}, center: [{i * 0.001}, 0, 1]}}\n" for i in range(n))
    (tmp_path / "s.yaml").write_text(text)
    assert len(load_scene(tmp_path / "s.yaml").targets) == n
    s = scene_from_dict({"planes": [{"name": "w", "point": [4, 0, 0], "normal": [1e308, 0, 0]}]})
    assert s.planes[0].normal.tolist() == [1.0, 0.0, 0.0]


def test_estimate_overlay_prints_a_wrote_line(tmp_path, capsys):
    cv2.imwrite(str(tmp_path / "c.png"), np.full((48, 64, 3), 100, np.uint8))
    cv2.imwrite(str(tmp_path / "d.png"), np.full((48, 64), 1000, np.uint16))
    (tmp_path / "cam.json").write_text(json.dumps(CAM))
    assert main(["estimate", "--color", str(tmp_path / "c.png"), "--depth", str(tmp_path / "d.png"), "--camera",
                 str(tmp_path / "cam.json"), "--hand-box", "10,10,30,30", "--overlay", str(tmp_path / "o.png")]) == 0
    assert f"wrote {tmp_path / 'o.png'}" in capsys.readouterr().out and (tmp_path / "o.png").stat().st_size > 0


@pytest.mark.slow
def test_mediapipe_native_log_lines_are_silenced_unless_verbose(tmp_path):
    import subprocess
    import sys
    from pathlib import Path

    script = Path(sys.executable).with_name("deixis")
    if not script.is_file():
        pytest.skip("the deixis console script is not installed")
    img = tmp_path / "blank.png"
    cv2.imwrite(str(img), np.zeros((120, 160, 3), np.uint8))
    quiet = subprocess.run([str(script), "detect", str(img)], capture_output=True, text=True, timeout=120)
    assert quiet.returncode == 0 and "0 hand(s)" in quiet.stdout
    assert "W0000" not in quiet.stderr and "XNNPACK" not in quiet.stderr and "absl" not in quiet.stderr
    loud = subprocess.run([str(script), "detect", str(img), "-v"], capture_output=True, text=True, timeout=120)
    assert loud.returncode == 0 and ("XNNPACK" in loud.stderr or "W0000" in loud.stderr)


def test_an_unknown_option_is_reported_by_its_command(capsys):
    # "deixis run SRC --json" (run has no --json): the run command's usage and name, exit 2
    assert main(["run", "synth", "--json"]) == 2
    err = capsys.readouterr().err
    assert "deixis run: error: unrecognized arguments: --json" in err and "usage: deixis run" in err
    assert main(["--bogus"]) == 2
    assert "deixis: error: unrecognized arguments: --bogus" in capsys.readouterr().err
