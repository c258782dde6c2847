"""The keypoint frame, the refinement's features, the shipped model and keypoint_refined."""

import json

import numpy as np
import pytest

from deixis.direction import check_method_params, estimate_direction, method_parameters
from deixis.direction.keypoints import frame_angles, keypoint_frame
from deixis.direction.refine import (
    MODEL_PATH,
    REFINE_FEATURES,
    RefineModel,
    apply_correction,
    load_model,
    refine_features,
    wrap_axis_deg,
)
from deixis.direction.uncertainty import SIGMA_WEIGHTS
from deixis.errors import InputError
from deixis.synth.variation import FAMILIES

from .test_keypoints import INTR, _err, _hand, _project


def test_keypoint_frame_is_orthonormal_and_holds_the_finger():
    rng = np.random.default_rng(0)
    mcp = np.array([0.05, -0.02, 1.1])
    tip = mcp + 0.09 * np.array([0.6, 0.3, -0.74]) / np.linalg.norm([0.6, 0.3, -0.74])
    f = keypoint_frame(_project(mcp[None])[0], _project(tip[None])[0], INTR)
    assert f is not None and np.allclose(f @ f.T, np.eye(3), atol=1e-12)
    th, ph = frame_angles((tip - mcp) / 0.09, f)
    assert abs(ph) < 1e-6  # the finger lies in the interpretation plane of exact keypoints
    assert 0 < th < 90  # it points toward the camera (z falls from knuckle to tip)
    # (theta, phi) round trip through apply_correction
    d = rng.normal(size=3)
    d /= np.linalg.norm(d)
    th, ph = frame_angles(d, f)
    back = apply_correction({"th_final": th, "ph_final": ph}, f, np.zeros(2))
    assert np.allclose(back, d, atol=1e-9)
    assert keypoint_frame(np.array([10.0, 10.0]), np.array([10.0, 10.0]), INTR) is None
    assert wrap_axis_deg(170.0) == pytest.approx(-10.0) and wrap_axis_deg(-95.0) == pytest.approx(85.0)


def test_refine_features_from_keypoint_line_info():
    assert refine_features({}) is None
    d = np.array([1.0, 0.2, -0.3]) / np.linalg.norm([1.0, 0.2, -0.3])
    pts, uv, mcp_px, tip_px = _hand(np.random.default_rng(1), d)
    est = estimate_direction(pts, method="keypoint_line", pixels_uv=uv, index_mcp_px=mcp_px,
                             index_tip_px=tip_px, intrinsics=INTR)
    x = refine_features(est.info)
    assert x is not None and x.shape == (len(REFINE_FEATURES),) and np.all(np.isfinite(x))
    # the final line's own angles are features; its difference to itself is not one
    f = keypoint_frame(mcp_px, tip_px, INTR)
    th, ph = frame_angles(est.direction, f)
    i = REFINE_FEATURES.index("th_final")
    assert x[i] == pytest.approx(th / 90.0) and x[i + 1] == pytest.approx(ph / 30.0)


def test_shipped_model_loads_and_refined_method_runs():
    m = load_model()
    assert m.w1.shape[0] == len(REFINE_FEATURES)
    assert m.meta["families"] == sorted(FAMILIES)  # the shipped model saw every family ...
    assert 20261214 not in m.meta["seeds"] and 7 not in m.meta["seeds"]  # ... never the benchmark's or check seed
    # its sigma weights are the ones fitted with it (out-of-fold corrections)
    assert tuple(m.meta["sigma_weights"]) == pytest.approx(SIGMA_WEIGHTS["keypoint_refined"], abs=1e-4)
    d = np.array([1.0, 0.2, -0.3]) / np.linalg.norm([1.0, 0.2, -0.3])
    pts, uv, mcp_px, tip_px = _hand(np.random.default_rng(2), d)
    kw = {"pixels_uv": uv, "index_mcp_px": mcp_px, "index_tip_px": tip_px, "intrinsics": INTR}
    base = estimate_direction(pts, method="keypoint_line", **kw)
    ref = estimate_direction(pts, method="keypoint_refined", **kw)
    assert ref.ok and ref.sign_source == "keypoints" and float(ref.direction @ d) > 0
    assert ref.info["correction_deg"] == pytest.approx(_err(ref.direction, base.direction), abs=1e-6)
    assert _err(ref.direction, d) < 8.0 and ref.sigma_deg > 0
    # without keypoints it is keypoint_line's fallback, unchanged
    a = estimate_direction(pts, method="keypoint_refined", human_center=np.array([-0.4, 0, 1.2]))
    b = estimate_direction(pts, method="keypoint_line", human_center=np.array([-0.4, 0, 1.2]))
    assert np.allclose(a.direction, b.direction) and "correction_deg" not in a.info


def test_refined_method_parameters_are_checked_by_name():
    params = method_parameters("keypoint_refined")
    assert params is not None and params["model"] == "" and "keypoint_sigma_px" in params
    check_method_params("keypoint_refined", {"model": "", "margin_px": 2.0})
    with pytest.raises(InputError, match="'keypoint_refined' has no parameter 'bogus'"):
        check_method_params("keypoint_refined", {"bogus": 1})
    # a value of the wrong kind is refused for every caller, not only the CLI
    with pytest.raises(InputError, match=r"'plane_sweep': parameter n2 expects a whole number \(default 4\), got 'abc'"):
        check_method_params("plane_sweep", {"n2": "abc"})
    with pytest.raises(InputError, match="parameter margin_px expects a finite number"):
        check_method_params("keypoint_refined", {"margin_px": float("nan")})
    check_method_params("plane_sweep", {"n2": np.int64(3), "eps2": np.float32(0.3)})  # numpy numbers are numbers


def test_model_file_is_checked(tmp_path):
    d = json.loads(MODEL_PATH.read_text())
    RefineModel.from_json(d)
    with pytest.raises(InputError, match="feature list does not match"):
        RefineModel.from_json({**d, "features": d["features"][:-1]})
    bad = {**d, "w2": np.zeros((3, 2)).tolist()}
    with pytest.raises(InputError, match=r"expected w1 \(\d+, H\), w2 \(H, 2\)"):
        RefineModel.from_json(bad)
