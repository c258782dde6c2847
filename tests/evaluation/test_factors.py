"""Factor tables, sigma reliability, simulated detector keypoints, the family evaluation and
the README's accuracy figure kept from going stale."""

import re
from pathlib import Path

import numpy as np
import pytest

from deixis.evaluation.factors import (
    factor_table,
    forearm_bin,
    los_bin,
    reliability,
    simulate_detector_keypoints,
)
from deixis.evaluation.families import evaluate_families

README = Path(__file__).resolve().parents[2] / "README.md"


@pytest.mark.parametrize(("x", "want"), [(None, "unknown"), (0.0, "0-15"), (15.0, "15-30"),
                                         (29.9, "15-30"), (90.0, "75-90"), (float("nan"), "unknown")])
def test_los_bins(x, want):
    assert los_bin(x) == want


def test_forearm_bins_and_tables():
    assert forearm_bin(49.9) == "40-50" and forearm_bin(3.0) == "0-10" and forearm_bin(51.0) == "50-90"
    rows = [{"los": "15-30", "axis_error_deg": 10.0}, {"los": "15-30", "axis_error_deg": None},
            {"los": "75-90", "axis_error_deg": 30.0}]
    t = factor_table(rows, "los")
    assert list(t) == ["15-30", "75-90"]
    assert t["15-30"] == {"count": 2, "failed": 1, "mean_axis_error_deg": 10.0,
                          "median_axis_error_deg": 10.0, "within_20": 0.5}
    assert t["75-90"]["within_20"] == 0.0


def test_reliability_counts_errors_within_sigma():
    assert reliability([])["count"] == 0
    rows = [{"axis_error_deg": e, "sigma_deg": 10.0, "uncertain": e > 15} for e in (1, 5, 9, 12, 25)]
    r = reliability(rows)
    assert r["within_1sigma"] == pytest.approx(0.6) and r["within_2sigma"] == pytest.approx(0.8)
    assert r["uncertain"] == pytest.approx(0.2) and r["mean_error_uncertain_deg"] == 25.0


def test_simulated_keypoints_noise_and_outliers():
    rng = np.random.default_rng(0)
    m, t = np.array([100.0, 100.0]), np.array([130.0, 90.0])
    off = np.array([np.r_[simulate_detector_keypoints(m, t, rng, outlier_p=0.0)[0] - m] for _ in range(2000)])
    assert off.std(axis=0) == pytest.approx([3.0, 3.0], abs=0.2)
    big = [np.linalg.norm(simulate_detector_keypoints(m, t, rng, sigma_px=0.0, outlier_p=1.0)[0] - m)
           for _ in range(200)]
    assert 0.3 < np.mean(np.array(big) > 0) < 0.7 and max(big) <= 25.0


def test_readme_figure_is_not_stale(tmp_path):
    """The README's fixed-set figure, recomputed (fails when the default moves by > 0.5 deg)."""
    text = README.read_text()
    m = re.search(r"fixed check set \((\d+) frames of ([\w-]+), seed (\d+)\): default mean axis error "
                  r"\*\*([\d.]+)°\*\*", text)
    assert m, "README lacks the fixed check set figure printed by benchmarks/bench_accuracy.py --check"
    count, family, seed, figure = int(m[1]), m[2], int(m[3]), float(m[4])
    rep = evaluate_families([family], count=count, seed=seed, cache=tmp_path)
    got = rep["families"][family]["mean_axis_error_deg"]
    assert got == pytest.approx(figure, abs=0.5)
    assert rep["held_out"] == [family] and rep["pooled"]["count"] == count
