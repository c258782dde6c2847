import numpy as np
import pytest

from deixis.evaluation.targets import (
    anova,
    classification_metrics,
    confusion_matrix,
    deviation_components,
)
from deixis.targets import Plane


def test_hand_made_confusion():
    true = ["A", "A", "A", "B", "B", "C"]
    pred = ["A", "A", "B", "B", None, "A"]
    labels, m = confusion_matrix(true, pred, ["A", "B", "C"])
    assert labels == ["A", "B", "C", "none"]
    assert m.tolist() == [[2, 1, 0, 0], [0, 1, 0, 1], [1, 0, 0, 0]]
    r = classification_metrics(true, pred, ["A", "B", "C"])
    a, b, c = (r["per_target"][k] for k in "ABC")
    assert a["precision"] == pytest.approx(2 / 3) and a["recall"] == pytest.approx(2 / 3)
    assert b["precision"] == pytest.approx(1 / 2) and b["recall"] == pytest.approx(1 / 2)
    assert c["f1"] == 0.0
    assert r["f1_mean"] == pytest.approx((2 / 3 + 1 / 2 + 0) / 3)


def test_deviation_components_on_wall_and_ceiling():
    wall = Plane("wall", np.array([4.0, 0, 0]), np.array([-1.0, 0, 0]))
    tot, h, v = deviation_components(np.array([4.0, 0.3, 1.9]), np.array([4.0, 0.0, 1.5]), wall, np.array([1.0, 0, 0]))
    assert (tot, h, v) == pytest.approx((0.5, 0.3, 0.4))
    ceil = Plane("ceiling", np.array([0, 0, 2.7]), np.array([0, 0, -1.0]))
    _, h, v = deviation_components(np.array([2.5, 0.1, 2.7]), np.array([2.0, 0.0, 2.7]), ceil, np.array([1.0, 0, 0]))
    assert (h, v) == pytest.approx((0.1, 0.5))  # toward-away from the person is "vertical"


def test_anova():
    rng = np.random.default_rng(0)
    same = anova({"a": rng.normal(0, 1, 50), "b": rng.normal(0, 1, 50)})
    diff = anova({"a": rng.normal(0, 1, 50), "b": rng.normal(2, 1, 50)})
    assert same["p"] > 0.01 and diff["p"] < 1e-6
    assert anova({"a": [1.0, 2.0]})["p"] is None
