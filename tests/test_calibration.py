import numpy as np
import pytest

from deixis.calibration import CalibrationProfile, fit_direction_offset, fit_plane_calibration
from deixis.errors import InputError
from deixis.io.profiles import load_profiles, save_profiles


def test_per_axis_regression_recovers_a_linear_distortion():
    true = np.array([[0.0, 0.0], [1.0, 0.5], [2.0, 2.0], [-1.0, 1.0]])
    est = np.c_[true[:, 0] * 0.8 + 0.3, true[:, 1] * 1.2 - 0.5]
    cal = fit_plane_calibration(est, true)
    assert cal.apply(est) == pytest.approx(true)
    aff = fit_plane_calibration(est, true, "affine")
    assert aff.apply(est) == pytest.approx(true)


def test_calibration_needs_enough_targets():
    with pytest.raises(InputError, match="at least 2"):
        fit_plane_calibration(np.zeros((1, 2)), np.zeros((1, 2)))
    with pytest.raises(InputError, match="not collinear"):
        fit_plane_calibration(np.array([[0, 0], [1, 1], [2, 2.0]]), np.zeros((3, 2)), "affine")


def test_direction_offset():
    true = np.array([[1.0, 0, 0], [0, 1.0, 0]])
    est = np.array([[np.cos(0.1), np.sin(0.1), 0], [-np.sin(0.1), np.cos(0.1), 0]])
    off = fit_direction_offset(est, true)
    assert off.azimuth_deg == pytest.approx(np.degrees(0.1)) and off.elevation_deg == pytest.approx(0)
    assert off.apply(est[0]) == pytest.approx(true[0])


def test_profiles_round_trip_and_bad_files(tmp_path):
    prof = CalibrationProfile({"ceiling": fit_plane_calibration(np.array([[0, 0], [1, 1.0]]), np.array([[0, 1], [2, 3.0]]))})
    p = save_profiles(tmp_path / "p.json", {"anna": prof})
    back = load_profiles(p)
    assert back["anna"].planes["ceiling"].apply(np.array([1.0, 1.0])) == pytest.approx([2.0, 3.0])
    (tmp_path / "bad.json").write_text('{"users": {"x": {"planes": {"w": {"model": "cubic"}}}}}')
    with pytest.raises(InputError, match="users.x.planes.w: model must be one of"):
        load_profiles(tmp_path / "bad.json")
