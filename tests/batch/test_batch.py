"""Batch work: identical results from the local process pool and a local Ray with 2 CPUs."""

import json

import pytest

from deixis.cli import main


@pytest.fixture(scope="module")
def recordings(tmp_path_factory):
    from deixis.synth.dataset import write_synth_dataset

    root = tmp_path_factory.mktemp("recs")
    paths = []
    for i in range(3):
        write_synth_dataset(root / f"r{i}", count=4, seed=20 + i)
        paths.append(str(root / f"r{i}"))
    return paths


def test_local_and_ray_give_identical_results(recordings, tmp_path, capsys):
    pytest.importorskip("ray")
    pq = pytest.importorskip("pyarrow.parquet")
    assert main(["batch", *recordings, "--out", str(tmp_path / "local"), "--detector", "truth", "--workers", "2"]) == 0
    assert main(["batch", *recordings, "--out", str(tmp_path / "ray"), "--engine", "ray", "--workers", "2",
                 "--detector", "truth"]) == 0
    a = (tmp_path / "local" / "results.jsonl").read_text()
    b = (tmp_path / "ray" / "results.jsonl").read_text()
    assert a == b and len(a.splitlines()) == 24  # 4 frames x 3 recordings x (fused, hand_geometry)
    t = pq.read_table(tmp_path / "local" / "results.parquet")
    assert t.num_rows == 24 and "target" in t.column_names
    s = json.loads((tmp_path / "ray" / "summary.json").read_text())
    assert s["failed"] == 0 and len(s["recordings"]) == 3


def test_a_failing_recording_is_listed_and_the_batch_goes_on(recordings, tmp_path, capsys):
    import shutil

    bad = tmp_path / "bad"
    shutil.copytree(recordings[0], bad)
    shutil.rmtree(bad / "annot")
    (bad / "annot").mkdir()  # an empty data set: the task fails with a reason
    rc = main(["batch", recordings[1], str(bad), "--out", str(tmp_path / "o"), "--detector", "truth", "--retries", "1"])
    out = capsys.readouterr().out
    assert rc == 1 and "FAILED" in out and "holds no img" in out
    s = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert s["failed"] == 1 and s["recordings"][0]["status"] == "ok"


def test_eval_engines_agree(recordings):
    from deixis.evaluation import evaluate_isl

    serial = evaluate_isl(recordings[0])
    pooled = evaluate_isl(recordings[0], engine="local", workers=2)
    assert [x["direction"] for x in serial["samples"]] == [x["direction"] for x in pooled["samples"]]
    assert serial["mean_axis_error_deg"] == pooled["mean_axis_error_deg"]
