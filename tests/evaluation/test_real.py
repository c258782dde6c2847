"""The whole chain on the real D435 recording against the hand labels (benchmarks/labels/), and
the README's table of it kept fresh. Runs the default pipeline and the baseline: slow."""

import importlib.util
import re

import numpy as np
import pytest

from deixis.camera import load_camera
from deixis.evaluation.real import load_labels, manual_rays
from deixis.io.images import read_depth
from tests.conftest import ROOT

LABELS = ROOT / "benchmarks" / "labels" / "realsense-two-people-pointing"


def _bench():
    spec = importlib.util.spec_from_file_location("bench_real", ROOT / "benchmarks" / "bench_real.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_labels_cover_every_frame_and_lift(sample_data):
    folder = sample_data / "realsense-two-people-pointing"
    labels = load_labels(LABELS)
    assert sorted(labels) == sorted(p.stem for p in (folder / "color").glob("*.png"))
    assert all(len(v) == 2 for v in labels.values())
    cam = load_camera(folder / "camera.json")
    lab = next(p for p in labels["00045"] if p.person == "seated")
    rays = manual_rays(lab, read_depth(folder / "depth" / "00045.png"), cam)
    o, d = rays["right"]["arm"]
    assert 2.2 < o[2] < 2.7 and abs(np.linalg.norm(d) - 1) < 1e-9
    assert d[0] > 0.5  # across the body to the image right


@pytest.mark.slow
def test_real_recording_decisions_rays_and_readme(sample_data, tmp_path):
    rep = _bench().main(["--data", str(sample_data / "realsense-two-people-pointing"),
                         "--json", str(tmp_path / "r.json")])
    ours, base = rep["deixis defaults"]["all"], rep["baseline"]["all"]
    assert ours["recall"] >= 0.95
    assert ours["arm_false_alarm_rate"] <= 0.05 and ours["false_alarm_rate"] <= 0.05
    assert ours["arm_right"] == ours["found"]
    assert ours["recall"] > base["recall"] and ours["arm_false_alarms"] <= base["arm_false_alarms"]
    assert ours["angles"]["shoulder_wrist"]["arm"]["median"] <= 10.0
    # the README's tables are this benchmark's output (python benchmarks/bench_real.py --write-readme)
    bench = _bench()
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    for name in ("decisions",):
        block = "\n".join(bench.BLOCK_TABLES[name](rep))
        assert f"<!-- bench_real {name} -->\n{block}\n<!-- /bench_real {name} -->" in readme, \
            f"README's {name} table is stale: run python benchmarks/bench_real.py --write-readme"
    med = re.search(r"\| deixis defaults \| `shoulder_wrist` \| ([\d.]+)°", readme)
    assert med and abs(float(med[1]) - ours["angles"]["shoulder_wrist"]["arm"]["median"]) < 0.5
