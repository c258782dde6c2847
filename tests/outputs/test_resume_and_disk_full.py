"""Event logs under real failure: SIGKILL then --resume (heartbeats every 10 frames), two runs on
one file, and a disk that fills up (a small tmpfs mounted by the test; skipped where mount is not
allowed)."""

from __future__ import annotations

import contextlib
import json
import os
import subprocess
import sys
import time
from collections import Counter

import pytest

DEIXIS = [sys.executable, "-m", "deixis"]


def _lines(path):
    raw = path.read_bytes().decode()
    assert raw.endswith("\n"), "a torn last line"
    return [json.loads(x) for x in raw.splitlines()]


def _wait_for(path, size, proc, timeout=90):
    deadline = time.time() + timeout
    while time.time() < deadline and (not path.exists() or path.stat().st_size < size):
        if proc.poll() is not None:
            break
        time.sleep(0.05)


@pytest.mark.slow
def test_sigkill_then_resume_with_sparse_heartbeats_writes_each_event_once(tmp_path):
    cfg = tmp_path / "c.yaml"
    cfg.write_text("heartbeat_every: 10\n")
    ev = tmp_path / "e.jsonl"
    cmd = [*DEIXIS, "run", "synth", "--frames", "160", "--config", str(cfg), "--events", str(ev), "--quiet",
           "--fsync-interval", "0"]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    _wait_for(ev, 2500, proc)  # past the first episode's start, before the end
    proc.kill()
    proc.communicate(timeout=30)
    before = ev.read_bytes()
    assert b"episode_started" in before
    done = subprocess.run([*cmd, "--resume"], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    lines = _lines(ev)
    assert lines[0]["event"] == "log_started" and sum(x["event"] == "log_started" for x in lines) == 1
    beats = [x["frame"] for x in lines if x["event"] == "heartbeat"]
    assert beats == list(range(0, 160, 10))  # every heartbeat once, in order
    keyed = Counter((x["event"], x["frame"], x.get("episode")) for x in lines if x["event"] != "log_started")
    assert max(keyed.values()) == 1  # no event written twice
    started = [x["episode"] for x in lines if x["event"] == "episode_started"]
    ended = [x["episode"] for x in lines if x["event"] == "episode_ended"]
    assert len(started) == len(set(started)) and sorted(started) == sorted(ended)  # ids unique, all ended


@pytest.mark.slow
def test_a_second_run_on_the_same_log_is_locked_out(tmp_path):
    ev = tmp_path / "e.jsonl"
    first = subprocess.Popen([*DEIXIS, "run", "synth", "--frames", "400", "--events", str(ev), "--quiet"],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        _wait_for(ev, 500, first)
        second = subprocess.run([*DEIXIS, "run", "synth", "--frames", "5", "--events", str(ev), "--overwrite",
                                 "--quiet"], capture_output=True, text=True, timeout=120)
        assert second.returncode == 2 and "in use by another deixis run" in second.stderr, second.stderr
        resumed = subprocess.run([*DEIXIS, "run", "synth", "--frames", "400", "--events", str(ev), "--resume",
                                  "--quiet"], capture_output=True, text=True, timeout=120)
        assert resumed.returncode == 2 and "in use" in resumed.stderr
    finally:
        first.terminate()
        first.communicate(timeout=60)
    lines = _lines(ev)  # the first run's log: no NUL bytes, no mixed lines
    assert b"\0" not in ev.read_bytes() and lines[0]["event"] == "log_started"


@contextlib.contextmanager
def _tmpfs(path, size="64k", ro=False):
    path.mkdir()
    opts = f"size={size}" + (",ro" if ro else "")
    r = subprocess.run(["mount", "-t", "tmpfs", "-o", opts, "tmpfs", str(path)], capture_output=True, text=True)
    if r.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here ({r.stderr.strip() or 'mount failed'})")
    try:
        yield path
    finally:
        subprocess.run(["umount", str(path)], capture_output=True)


def test_a_full_disk_stops_the_run_keeps_complete_lines_and_says_what_was_lost(tmp_path):
    with _tmpfs(tmp_path / "small", "64k") as small:
        ev = small / "e.jsonl"
        r = subprocess.run([*DEIXIS, "run", "synth", "--frames", "600", "--events", str(ev), "--quiet"],
                           capture_output=True, text=True, timeout=300)
        assert r.returncode == 1, r.stderr
        assert "write failed" in r.stderr and "are lost" in r.stderr and "Traceback" not in r.stderr
        lines = _lines(ev)  # ends on a complete line
        beats = [x["frame"] for x in lines if x["event"] == "heartbeat"]
        assert beats == list(range(len(beats))) and 0 < len(beats) < 600
        kept = int(r.stderr.split("the file keeps ")[1].split(" bytes")[0])
        assert kept == ev.stat().st_size


def test_dev_full_and_a_read_only_overlay_folder_exit_1(tmp_path):
    r = subprocess.run([*DEIXIS, "run", "synth", "--frames", "3", "--events", "/dev/full", "--overwrite", "--quiet"],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 1 and "No space left on device" in r.stderr and "Traceback" not in r.stderr
    with _tmpfs(tmp_path / "ro", "64k", ro=True) as ro:
        r = subprocess.run([*DEIXIS, "run", "synth", "--frames", "3", "--overlay", str(ro / "ov"), "--quiet"],
                           capture_output=True, text=True, timeout=120)
        assert r.returncode in (1, 2) and "Traceback" not in r.stderr, r.stderr
        assert "read-only" in r.stderr.lower() or "not writable" in r.stderr, r.stderr
        assert not os.listdir(ro)


def test_a_full_disk_under_the_mcap_recording_stops_the_run(tmp_path):
    with _tmpfs(tmp_path / "small", "64k") as small:
        r = subprocess.run([*DEIXIS, "run", "synth", "--frames", "300", "--record", str(small / "r.mcap"), "--quiet"],
                           capture_output=True, text=True, timeout=300)
        assert r.returncode == 1 and "MCAP recording" in r.stderr and "are lost" in r.stderr, r.stderr
        assert "Traceback" not in r.stderr
