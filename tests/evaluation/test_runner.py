import json

import pytest

from deixis.cli import main
from deixis.evaluation import evaluate_isl
from deixis.evaluation.report import format_direction_report
from deixis.synth.dataset import band_plan, write_synth_dataset

KEYS = ("count", "failed", "mean_error_deg", "mean_axis_error_deg", "accuracy", "accuracy_axis",
        "per_band", "timing_ms", "samples")


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    d = tmp_path_factory.mktemp("ds")
    write_synth_dataset(d, count=9, seed=4)
    return d


def test_band_plan_matches_the_seed():
    plan = band_plan()
    assert len(plan) == 184 and plan.count("close") == 42 and plan.count("far") == 116
    assert plan.count("distant") == 26
    assert band_plan(10).count("far") == 6


def test_report_keys_and_values(dataset):
    rep = evaluate_isl(dataset)
    for k in KEYS:
        assert k in rep
    assert rep["count"] == 9
    assert set(rep["accuracy"]) == {"10", "15", "20"} and set(rep["accuracy_axis"]) == {"10", "15", "20"}
    assert set(rep["per_band"]) >= {"close", "far", "distant"}
    for v in rep["per_band"].values():
        assert {"count", "mean_axis_error_deg", "accuracy_axis"} <= set(v)
    s = rep["samples"][0]
    for k in ("id", "direction", "error_deg", "axis_error_deg", "time_ms", "bound_deg", "status", "reason"):
        assert k in s
    assert 0 <= rep["accuracy_axis"]["20"] <= 1 and rep["timing_ms"]["median"] > 0
    assert "Table" not in format_direction_report(rep) and "accuracy (axis)" in format_direction_report(rep)


def test_bad_sample_is_counted_and_run_goes_on(dataset, tmp_path):
    import shutil

    copy = tmp_path / "c"
    shutil.copytree(dataset, copy)
    (copy / "depth_images" / "depth2.png").write_bytes(b"")
    rep = evaluate_isl(copy)
    assert rep["count"] == 9 and rep["failed"] >= 1
    bad = [s for s in rep["samples"] if s["id"] == 2][0]
    assert bad["status"] == "failed" and "empty" in bad["reason"]


def test_cli_synth_and_eval(tmp_path, capsys):
    out = tmp_path / "s"
    assert main(["synth", str(out), "--count", "4", "--seed", "2"]) == 0
    assert "wrote 4 samples" in capsys.readouterr().out
    assert main(["synth", str(out), "--count", "4"]) == 2  # no overwrite
    assert "--overwrite" in capsys.readouterr().err
    js = tmp_path / "r.json"
    assert main(["eval", str(out), "--format", "isl", "--json", str(js), "--plots", str(tmp_path / "p"),
                 "--method", "plane_sweep_ref"]) == 0
    text = capsys.readouterr().out
    assert "mean error (axis)" in text and "per" not in text.split("\n")[0]
    rep = json.loads(js.read_text())
    for k in KEYS:
        assert k in rep
    assert rep["method"] == "plane_sweep_ref"
    assert (tmp_path / "p" / "cumulative_accuracy.png").stat().st_size > 1000
    assert main(["eval", str(tmp_path / "missing")]) == 2
    assert "does not exist" in capsys.readouterr().err


def test_detector_boxes_are_used_and_misses_counted(dataset, capsys):
    """MediaPipe finds no hands in the generator's cartoon renders: every sample is a counted
    failure with its reason, and the run completes."""
    pytest.importorskip("mediapipe")
    assert main(["eval", str(dataset), "--boxes", "detector", "--limit", "2"]) == 0
    out = capsys.readouterr().out
    assert "failed: 2" in out and "the detector found no hand" in out


def test_cli_family_synth_and_factor_tables(tmp_path, capsys):
    out = tmp_path / "fam"
    assert main(["synth", str(out), "--count", "3", "--seed", "4", "--family", "azure_kinect-b"]) == 0
    meta = json.loads((out / "meta" / "img0.json").read_text())
    assert meta["factors"]["sensor"] == "azure_kinect" and len(meta["index_tip_px"]) == 2
    assert main(["synth", str(tmp_path / "x"), "--count", "1", "--family", "nope"]) == 2
    assert "unknown family 'nope'" in capsys.readouterr().err
    js = tmp_path / "r.json"
    assert main(["eval", str(out), "--json", str(js), "--keypoints", "truth"]) == 0
    text = capsys.readouterr().out
    assert "angle to line of sight" in text and "sigma:" in text
    rep = json.loads(js.read_text())
    assert rep["keypoints"] == "truth" and rep["by_factor"]["sensor"]["azure_kinect"]["count"] == 3
    assert rep["reliability"]["count"] + rep["failed"] == 3
    assert main(["eval", str(out), "--method", "pca", "--param", "n2=3"]) == 2
    assert "direction method 'pca' has no parameter 'n2'" in capsys.readouterr().err
