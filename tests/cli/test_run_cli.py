import json
import signal
import subprocess
import sys
import time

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
    proc = subprocess.Popen([sys.executable, "-m", "deixis", "run", "synth", "--frames", "2000", "--events", str(ev),
                             "--quiet"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 60
    while time.time() < deadline and (not ev.exists() or ev.stat().st_size < 2000):
        time.sleep(0.2)
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=60)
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
