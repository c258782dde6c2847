import json
import signal
import subprocess
import sys
import time

import pytest

from deixis.cli import main


def test_run_synth_writes_events_and_overlays(tmp_path, capsys):
    ev = tmp_path / "e.jsonl"
    rc = main(["run", "synth", "--frames", "50", "--events", str(ev), "--overlay", str(tmp_path / "ov"), "--quiet"])
    assert rc == 0
    out = capsys.readouterr().out
    assert "50 frames" in out and "episode 0" in out
    lines = [json.loads(x) for x in ev.read_text().splitlines()]
    assert lines[0]["event"] == "log_started" and lines[1]["event"] == "heartbeat" and any(x["event"] == "episode_ended" for x in lines)
    assert len(list((tmp_path / "ov").glob("frame_*.png"))) == 50
    # outputs are never overwritten without --overwrite
    assert main(["run", "synth", "--frames", "5", "--events", str(ev), "--quiet"]) == 2
    assert "--overwrite" in capsys.readouterr().err


def test_bad_sources(tmp_path, capsys):
    assert main(["run", str(tmp_path / "nothing")]) == 2
    assert "no such file or folder" in capsys.readouterr().err
    (tmp_path / "x.txt").write_text("hi")
    assert main(["run", str(tmp_path / "x.txt")]) == 2
    assert "expected an image folder" in capsys.readouterr().err


def test_ctrl_c_closes_every_file(tmp_path):
    ev = tmp_path / "e.jsonl"
    proc = subprocess.Popen([sys.executable, "-X", "faulthandler", "-m", "deixis", "run", "synth", "--frames", "2000",
                             "--events", str(ev), "--quiet"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 60
    while time.time() < deadline and (not ev.exists() or ev.stat().st_size < 2000):
        time.sleep(0.2)
    proc.send_signal(signal.SIGINT)
    try:
        out, err = proc.communicate(timeout=60)
    except subprocess.TimeoutExpired:
        # a hang: SIGABRT makes the CLI's fault handler print every thread's stack
        proc.send_signal(signal.SIGABRT)
        out, err = proc.communicate(timeout=30)
        pytest.fail(f"deixis run did not end within 60 s of SIGINT; its stacks:\n{err[-6000:]}")
    assert proc.returncode == 0, err
    assert "interrupted: closing outputs" in err and "frames in" in out
    lines = ev.read_text().splitlines()
    assert lines and all(json.loads(x)["event"] for x in lines)  # every line complete JSON


def test_sigkill_loses_little_and_resume_does_not_duplicate(tmp_path):
    ev = tmp_path / "e.jsonl"
    cmd = [sys.executable, "-m", "deixis", "run", "synth", "--frames", "200", "--events", str(ev), "--quiet"]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    deadline = time.time() + 60
    while time.time() < deadline and (not ev.exists() or ev.stat().st_size < 6000):
        time.sleep(0.1)
    proc.kill()  # SIGKILL: no clean-up at all
    proc.communicate(timeout=30)
    raw = ev.read_bytes().decode()
    complete = raw.splitlines()[: raw.count("\n")]
    assert complete and all(json.loads(x)["event"] for x in complete)  # valid JSON Lines up to the last line
    frames_before = [json.loads(x)["frame"] for x in complete if json.loads(x)["event"] == "heartbeat"]
    assert frames_before == list(range(len(frames_before)))  # nothing lost before the kill point
    rc = subprocess.run(cmd + ["--resume"], capture_output=True, text=True, timeout=300)
    assert rc.returncode == 0, rc.stderr
    beats = [json.loads(x)["frame"] for x in ev.read_text().splitlines() if json.loads(x)["event"] == "heartbeat"]
    assert beats == list(range(200))  # every frame exactly once


def test_sigterm_closes_bag_and_mcap_cleanly(tmp_path):
    from pathlib import Path

    from mcap.reader import make_reader
    from rosbags.highlevel import AnyReader

    bag, mc, ev = tmp_path / "bag", tmp_path / "r.mcap", tmp_path / "e.jsonl"
    proc = subprocess.Popen([sys.executable, "-m", "deixis", "run", "synth", "--frames", "2000", "--ros-out", str(bag),
                             "--record", str(mc), "--events", str(ev), "--quiet"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 90
    while time.time() < deadline and (not ev.exists() or ev.stat().st_size < 3000):
        time.sleep(0.2)
    proc.send_signal(signal.SIGTERM)
    proc.communicate(timeout=60)
    assert proc.returncode == 0
    with AnyReader([Path(bag)]) as r:
        counts = {c.topic: c.msgcount for c in r.connections}
    assert counts["/deixis/events"] > 0 and counts["/deixis/markers"] > 0
    summary = make_reader(mc.open("rb")).get_summary()
    assert summary is not None and summary.statistics.message_count > 0


def _real_folder(sample_data, out, names, metres=()):
    """A copy of real D435 frames; the depth of those in ``metres`` written in metres (a user's slip)."""
    import shutil

    import cv2
    import numpy as np

    rec = sample_data / "realsense-two-people-pointing"
    (out / "color").mkdir(parents=True)
    (out / "depth").mkdir()
    shutil.copy(rec / "camera.json", out / "camera.json")
    for n in names:
        shutil.copy(rec / "color" / n, out / "color" / n)
        mm = cv2.imread(str(rec / "depth" / n), cv2.IMREAD_UNCHANGED)
        cv2.imwrite(str(out / "depth" / n), np.round(mm / 1000).astype(np.uint16) if n in metres else mm)
    return out


def test_real_frames_in_the_wrong_unit(sample_data, tmp_path, capsys):
    # one frame's depth in metres: dropped with the reason, the run goes on
    rec = _real_folder(sample_data, tmp_path / "one", ["00020.png", "00021.png", "00022.png"], metres=["00021.png"])
    fr = tmp_path / "f.jsonl"
    assert main(["run", str(rec), "--frames-out", str(fr), "--quiet"]) == 0
    rows = [json.loads(x) for x in fr.read_text().splitlines()]
    assert [bool(r["error"]) for r in rows] == [False, True, False]
    assert "median depth 0.00" in rows[1]["error"] and "is the file in metres" in rows[1]["error"]
    assert rows[0]["people"] and rows[2]["people"]
    assert "3 frames" in capsys.readouterr().out
    # every frame in metres: bad input (exit 2) naming the first reason, not "0 with pointing"
    rec = _real_folder(sample_data, tmp_path / "all", ["00020.png", "00021.png"], metres=["00020.png", "00021.png"])
    assert main(["run", str(rec), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "none of its 2 frame(s) could be read; the first: 00020: depth image" in err
    assert "expected 0.05-50 m" in err
    assert main(["scene", "fit", str(rec), "--out", str(tmp_path / "s.yaml")]) == 2
    assert "no readable frame; the first: 00020: depth image" in capsys.readouterr().err


def test_unknown_method_is_refused_before_the_run(tmp_path, capsys):
    assert main(["run", "synth", "--frames", "5", "--method", "keypoint_refned", "--quiet"]) == 2
    assert "method must be one of" in capsys.readouterr().err


def test_json_lines_to_standard_output(sample_data, tmp_path):
    # '-' writes the per-frame results (or the events) to standard output, through a pipe, with
    # the run's summary on stderr so stdout holds JSON Lines alone; no file named '-' appears
    import os
    from pathlib import Path

    import deixis

    rec = _real_folder(sample_data, tmp_path / "rec", ["00020.png", "00021.png"])
    cmd = [sys.executable, "-m", "deixis", "run", str(rec), "--quiet"]
    env = {**os.environ, "PYTHONPATH": str(Path(deixis.__file__).parents[1])}  # this deixis, from tmp_path too
    kw = {"capture_output": True, "text": True, "timeout": 300, "cwd": tmp_path, "env": env}
    out = subprocess.run([*cmd, "--frames-out", "-"], **kw)
    assert out.returncode == 0, out.stderr
    rows = [json.loads(x) for x in out.stdout.splitlines()]
    assert [r["frame"] for r in rows] == [0, 1] and all(r["people"] for r in rows)
    assert "2 frames in" in out.stderr
    ev = subprocess.run([*cmd, "--events", "-"], **kw)
    assert ev.returncode == 0, ev.stderr
    kinds = [json.loads(x)["event"] for x in ev.stdout.splitlines()]
    assert kinds[0] == "log_started" and kinds.count("heartbeat") == 2
    assert not (tmp_path / "-").exists()
    both = subprocess.run([*cmd, "--events", "-", "--frames-out", "-"], **kw)
    assert both.returncode == 2 and "cannot both be '-'" in both.stderr


def test_realsense_without_its_system_library(capsys):
    # here pyrealsense2 is installed but libusb-1.0.so.0 is not: the message names the library
    import importlib

    import pytest

    try:
        importlib.import_module("pyrealsense2")
    except ModuleNotFoundError:
        pytest.skip("pyrealsense2 is not installed")
    except ImportError:
        assert main(["run", "realsense", "--quiet"]) == 2
        err = capsys.readouterr().err
        assert "missing dependency: pyrealsense2 is installed but could not be loaded" in err and "libusb" in err
        return
    pytest.skip("pyrealsense2 loads here")


def test_a_reader_that_closes_standard_output_ends_the_run_cleanly():
    """`deixis run ... --frames-out - | head -2`: the run stops when its reader goes, exit 0."""
    proc = subprocess.Popen([sys.executable, "-m", "deixis", "run", "synth", "--frames", "300", "--frames-out", "-"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    first = [json.loads(proc.stdout.readline()) for _ in range(2)]
    proc.stdout.close()
    err = proc.stderr.read().decode()
    assert proc.wait(timeout=120) == 0, err
    assert [r["frame"] for r in first] == [0, 1]
    assert "standard output closed by its reader" in err and "Traceback" not in err and "write failed" not in err
