import numpy as np
import pytest

from deixis.evaluation.metrics import DirectionMetric, angular_errors, summarise_errors


def test_angular_errors_known_cases():
    est = np.array([[1.0, 0, 0], [-1.0, 0, 0], [1.0, 1.0, 0], [0, 0, 2.0]])
    gt = np.array([[1.0, 0, 0], [1.0, 0, 0], [1.0, 0, 0], [0, 1.0, 0]])
    signed, axis = angular_errors(est, gt)
    assert signed.tolist() == pytest.approx([0, 180, 45, 90])
    assert axis.tolist() == pytest.approx([0, 0, 45, 90])


def test_summary_accuracy_and_within_means():
    s = summarise_errors([2.0, 8.0, 12.0, 18.0, 40.0], n_total=6)
    assert s["accuracy"] == pytest.approx({"10": 2 / 6, "15": 3 / 6, "20": 4 / 6})
    assert s["mean_within_deg"] == pytest.approx({"10": 5.0, "15": 22 / 3, "20": 10.0})
    assert s["mean_deg"] == pytest.approx(16.0)


def test_empty_summary():
    s = summarise_errors([], n_total=0)
    assert s["mean_deg"] is None and s["accuracy"]["10"] is None


def test_metric_protocol_and_groups():
    m = DirectionMetric()
    m.update(np.array([[1.0, 0, 0], [np.nan] * 3]), np.array([[1.0, 0, 0], [0, 1.0, 0]]),
             groups={"band": ["close", "far"]})
    m.update(np.array([[0.0, -1, 0]]), np.array([[0, 1.0, 0]]), groups={"band": ["far"]})
    out = m.compute()
    assert out["count"] == 3 and out["failed"] == 1
    assert out["mean_axis_error_deg"] == pytest.approx(0.0)
    assert out["mean_error_deg"] == pytest.approx(90.0)
    assert out["accuracy_axis"]["10"] == pytest.approx(2 / 3)
    assert out["accuracy"]["10"] == pytest.approx(1 / 3)
    assert out["per_band"]["far"]["count"] == 2 and out["per_band"]["far"]["failed"] == 1
    m.reset()
    assert m.compute()["count"] == 0
    with pytest.raises(ValueError, match="labels"):
        m.update(np.zeros((2, 3)) + 1, np.zeros((2, 3)) + 1, groups={"band": ["x"]})
