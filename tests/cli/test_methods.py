import pytest

from deixis.cli.methods import check_method
from deixis.errors import InputError


@pytest.mark.parametrize(
    ("method", "params", "match"),
    [
        ("plane_sweep", {"n2": "abc"}, r"--param n2: expected a whole number \(default 4\), got 'abc'"),
        ("plane_sweep", {"n2": 3.5}, r"--param n2: expected a whole number \(default 4\), got 3.5"),
        ("plane_sweep", {"n2": True}, r"--param n2: expected a whole number"),
        ("plane_sweep", {"eps2": "abc"}, r"--param eps2: expected a finite number \(default 0.33\)"),
        ("plane_sweep", {"threshold_m": "abc"}, r"--param threshold_m: expected a finite number of metres > 0"),
        ("plane_sweep", {"threshold_m": -0.05}, r"threshold_m: expected a finite number of metres > 0, got -0.05"),
        (None, {"min_points": "abc"}, r"--param min_points: expected a whole number >= 1 or auto"),
        (None, {"sign": "left"}, r"--param sign: expected one of auto, human, got 'left'"),
        (None, {"noise": "d435"}, r"--param noise: expected one of .*realsense_d4xx"),
        (None, {"score": "largest"}, r"--param score: expected one of inverse_depth, nearest"),
        ("pca", {"n2": 3}, r"'pca' has no parameter 'n2'"),
    ],
)
def test_bad_param_values_are_refused_before_any_sample(method, params, match):
    with pytest.raises(InputError, match=match):
        check_method(method, params)


def test_good_params_pass():
    assert check_method("plane_sweep", {"n2": 3, "eps2": 0.25, "eps3": 1, "threshold_m": 0.04}) == "plane_sweep"
    assert check_method(None, {"min_points": "auto", "sign": "human", "noise": "realsense_d4xx"}) == "keypoint_refined"
