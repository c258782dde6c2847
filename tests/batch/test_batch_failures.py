"""``deixis batch`` under failure, with real processes and signals: a worker killed with SIGKILL
(as the OOM killer would), SIGTERM to the main process, recordings whose every frame fails, bad
input that must not be retried, and the leftovers of a failed run."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import cv2
import numpy as np
import pytest

from deixis.cli import main

DEIXIS = [sys.executable, "-m", "deixis"]


@pytest.fixture(scope="module")
def recordings(tmp_path_factory):
    from deixis.synth.dataset import write_synth_dataset

    root = tmp_path_factory.mktemp("recs")
    for i in range(3):
        write_synth_dataset(root / f"r{i}", count=6, seed=40 + i)
    return [str(root / f"r{i}") for i in range(3)]


def _children(pid):
    try:
        with open(f"/proc/{pid}/task/{pid}/children") as fh:
            return [int(x) for x in fh.read().split()]
    except OSError:
        return []


def _alive(pid):
    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().split()[2] != "Z"
    except OSError:
        return False


def _start(recordings, out, *extra):
    return subprocess.Popen([*DEIXIS, "batch", *recordings, "--out", str(out), "--workers", "2", *extra],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _workers(proc, n=2, timeout=60):
    deadline = time.time() + timeout
    while time.time() < deadline:
        kids = _children(proc.pid)
        if len(kids) >= n:
            return kids
        time.sleep(0.01)
    pytest.fail("the batch started no workers")


@pytest.mark.slow
def test_a_killed_worker_is_replaced_and_every_recording_finishes(recordings, tmp_path):
    proc = _start(recordings, tmp_path / "o", "--detector", "mediapipe")
    kids = _workers(proc)
    os.kill(kids[0], signal.SIGKILL)
    out, err = proc.communicate(timeout=300)
    assert "Traceback" not in err and "BrokenProcessPool" not in err, err
    assert proc.returncode == 0, err
    assert "worker process died" in err
    s = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert s["complete"] and s["failed"] == 0 and [r["frames"] for r in s["recordings"]] == [6, 6, 6]
    assert len((tmp_path / "o" / "results.jsonl").read_text().splitlines()) == s["rows"]


@pytest.mark.slow
def test_a_worker_that_always_dies_fails_alone(recordings, tmp_path):
    """With --retries 0 the lost recordings fail with the reason; the others keep their results."""
    proc = _start(recordings, tmp_path / "o", "--detector", "mediapipe", "--retries", "0")
    kids = _workers(proc)
    os.kill(kids[0], signal.SIGKILL)
    out, err = proc.communicate(timeout=300)
    assert "Traceback" not in err
    s = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert proc.returncode == (1 if s["failed"] else 0)
    assert all("worker process died" in r["reason"] for r in s["recordings"] if r["status"] == "failed")
    assert "FAILED" in out or not s["failed"]


@pytest.mark.slow
def test_sigterm_is_forwarded_and_partial_results_are_written(recordings, tmp_path):
    proc = _start(recordings, tmp_path / "o", "--detector", "mediapipe")
    kids = _workers(proc)
    proc.send_signal(signal.SIGTERM)
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 143 and "Traceback" not in err, err
    time.sleep(0.5)
    assert not [k for k in kids if _alive(k)]  # no orphaned workers under PID 1
    s = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert s["complete"] is False and len(s["recordings"]) == 3
    assert all(r["status"] == "ok" or "SIGTERM" in r["reason"] for r in s["recordings"])
    # the leftovers of a stopped run do not block the rerun
    assert main(["batch", recordings[0], "--out", str(tmp_path / "o"), "--detector", "truth"]) == 0


def test_every_frame_failing_is_a_failed_recording_and_bad_input_is_not_retried(tmp_path, capsys, caplog):
    rec = tmp_path / "rec"
    (rec / "color").mkdir(parents=True)
    (rec / "depth").mkdir()
    (rec / "camera.json").write_text(json.dumps({"fx": 50.0, "fy": 50.0, "cx": 31.5, "cy": 23.5,
                                                 "width": 64, "height": 48}))
    for i in range(3):
        (rec / "color" / f"f{i}.png").write_bytes(b"not a png")
        cv2.imwrite(str(rec / "depth" / f"f{i}.png"), np.full((48, 64), 900, np.uint16))
    rc = main(["batch", str(rec), "--out", str(tmp_path / "o"), "--detector", "truth", "--retries", "3",
               "--workers", "1"])
    out = capsys.readouterr().out
    assert rc == 1 and "FAILED: bad input: every frame failed (3 dropped)" in out and "f0" in out
    assert "episodes.jsonl" in out  # the wrote line lists every output
    assert "attempt 2" not in caplog.text and "detector_options" not in caplog.text  # no retries, no config dump


def test_stills_of_a_data_set_make_no_episodes_across_samples(recordings, tmp_path, capsys):
    assert main(["batch", recordings[0], "--out", str(tmp_path / "o"), "--detector", "truth"]) == 0
    s = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert s["recordings"][0]["frames"] == 6 and s["recordings"][0]["episodes"] == 0
    assert (tmp_path / "o" / "episodes.jsonl").read_text() == ""
    # a finished batch is not replaced without --overwrite, also when only episodes.jsonl is there
    for name in ("results.parquet", "results.jsonl"):
        (tmp_path / "o" / name).unlink()
    assert main(["batch", recordings[0], "--out", str(tmp_path / "o"), "--detector", "truth"]) == 2
    assert "a finished batch" in capsys.readouterr().err
