"""keypoint_line on a cloud with known pixels, the parameter registry, the sigma model."""

import numpy as np
import pytest

from deixis.camera import Intrinsics
from deixis.direction import (
    DIRECTION_METHODS,
    check_method_params,
    estimate_direction,
    list_methods,
    method_parameters,
)
from deixis.direction.uncertainty import fit_sigma_weights, predict_sigma
from deixis.errors import InputError

FX = FY = 525.0
CX, CY = 319.5, 239.5
INTR = Intrinsics(FX, FY, CX, CY, 640, 480)


def _project(p):
    return np.c_[p[:, 0] / p[:, 2] * FX + CX, p[:, 1] / p[:, 2] * FY + CY]


def _hand(rng, d, z=1.0, n_fist=900):
    """A fist with an index finger along ``d`` from the knuckle, 1 m away, as a depth image sees
    it: one point per pixel (the front surface), with 2 mm depth noise."""
    d = d / np.linalg.norm(d)
    mcp = np.array([0.0, 0.0, z])
    t = rng.uniform(0, 0.085, 600)
    side = np.cross(d, [0, 0, 1.0]) if abs(d[2]) < 0.99 else np.array([1.0, 0, 0])
    side /= np.linalg.norm(side)
    up = np.cross(d, side)
    ang = rng.uniform(0, 2 * np.pi, 600)
    finger = mcp + np.outer(t, d) + 0.009 * (np.outer(np.cos(ang), side) + np.outer(np.sin(ang), up))
    fist = mcp - 0.045 * d + rng.uniform(-1, 1, (n_fist, 3)) * [0.04, 0.035, 0.025]
    pts = np.r_[finger, fist]
    uv = np.rint(_project(pts)).astype(int)
    # keep the nearest point per pixel
    order = np.argsort(pts[:, 2])
    _, first = np.unique(uv[order], axis=0, return_index=True)
    keep = order[first]
    pts, uv = pts[keep], uv[keep]
    pts = pts + np.c_[np.zeros((len(pts), 2)), rng.normal(0, 0.002, len(pts))]
    tip = mcp + 0.095 * d
    return pts, uv, _project(mcp[None])[0], _project(tip[None])[0]


def _err(a, b):
    return np.degrees(np.arccos(min(1.0, abs(float(a @ b) / np.linalg.norm(a) / np.linalg.norm(b)))))


@pytest.mark.parametrize(("d", "tol_deg"), [([1.0, 0.2, -0.3], 5.0), ([0.3, -1.0, -0.5], 5.0),
                                            ([0.2, 0.3, -1.0], 12.0)])  # the last 20 deg off end-on
def test_keypoint_line_recovers_finger_and_sign(d, tol_deg):
    d = np.array(d) / np.linalg.norm(d)
    rng = np.random.default_rng(1)
    pts, uv, mcp_px, tip_px = _hand(rng, d)
    est = estimate_direction(pts, method="keypoint_line", pixels_uv=uv, index_mcp_px=mcp_px,
                             index_tip_px=tip_px, intrinsics=INTR)
    assert est.ok and est.sign_source == "keypoints" and est.sign_resolved
    assert float(est.direction @ d) > 0  # toward the tip
    assert _err(est.direction, d) < tol_deg
    assert est.sigma_deg is not None and est.sigma_deg > 0
    assert "length_px" in est.info


def test_keypoint_line_on_a_strided_subset_of_a_large_segment():
    d = np.array([1.0, 0.2, -0.3]) / np.linalg.norm([1.0, 0.2, -0.3])
    pts, uv, mcp_px, tip_px = _hand(np.random.default_rng(3), d, z=0.4, n_fist=4000)
    kw = {"pixels_uv": uv, "index_mcp_px": mcp_px, "index_tip_px": tip_px, "intrinsics": INTR}
    sub = estimate_direction(pts, method="keypoint_line", max_points=1000, **kw)
    full = estimate_direction(pts, method="keypoint_line", max_points=len(pts), **kw)
    assert len(pts) > 3000 and sub.n_points == full.n_points == len(pts)
    # the mask is over the whole segment: only every k-th point can be in it
    assert 0 < sub.points_used < full.points_used
    assert _err(sub.direction, d) < 5.0 and _err(full.direction, d) < 5.0


def test_keypoint_line_without_keypoints_is_distal_line():
    rng = np.random.default_rng(2)
    pts, uv, _, _ = _hand(rng, np.array([1.0, 0.1, -0.2]))
    a = estimate_direction(pts, method="keypoint_line", human_center=np.array([-0.4, 0, 1.2]))
    b = estimate_direction(pts, method="distal_line", human_center=np.array([-0.4, 0, 1.2]))
    assert a.notes[0] == "no 2D index keypoints: distal_line"
    assert np.allclose(a.direction, b.direction)


def test_registry_lists_methods_and_rejects_unknown_parameters():
    methods = list_methods()
    assert set(methods) >= {"plane_sweep", "plane_sweep_ref", "pca", "distal_line", "keypoint_line"}
    assert methods["pca"] == {}
    assert method_parameters("plane_sweep") == {"n2": 4, "eps2": 0.33, "n3": 3, "eps3": 0.33}
    assert "keypoint_sigma_px" in method_parameters("keypoint_line")
    with pytest.raises(InputError, match=r"'plane_sweep' has no parameter 'n_first'; its parameters: eps2, eps3, n2, n3"):
        check_method_params("plane_sweep", {"n_first": 3})
    with pytest.raises(InputError, match="set by estimate_direction itself"):
        check_method_params("distal_line", {"noise": "kinect"})
    with pytest.raises(InputError, match="unknown direction method 'nope'"):
        check_method_params("nope", {})
    pts = _hand(np.random.default_rng(3), np.array([1.0, 0, 0]))[0]
    with pytest.raises(InputError, match="has no parameter 'eps9'"):
        estimate_direction(pts, method="plane_sweep", eps9=1)
    # a custom callable with **kwargs takes anything
    DIRECTION_METHODS["any_test"] = lambda points, axes, **kw: (np.ones(len(points), bool), [])
    try:
        assert estimate_direction(pts, method="any_test", whatever=1).ok
    finally:
        DIRECTION_METHODS.pop("any_test")


def test_uncertain_flag_for_end_on_and_few_points():
    end_on = predict_sigma("keypoint_line", direction=np.array([0.05, 0, -1.0]) / np.hypot(0.05, 1),
                           origin=np.array([0.0, 0, 1.0]), points_used=200, n_points=400,
                           bound_deg=2.0, notes=[], info={"length_px": 3.0})
    assert end_on.uncertain and "end-on" in end_on.reasons[0] and end_on.angle_to_los_deg < 5
    few = predict_sigma("pca", direction=np.array([1.0, 0, 0]), origin=np.array([0.0, 0, 2.0]),
                        points_used=8, n_points=8, bound_deg=2.0, notes=[], info={})
    assert few.uncertain and any("too few" in r for r in few.reasons)


def test_fit_sigma_weights_covers_68_percent():
    rng = np.random.default_rng(4)
    n = 400
    scale = rng.uniform(2, 20, n)
    x = np.c_[np.ones(n), np.log(scale), rng.normal(size=(n, 8))]
    err = scale * np.sqrt(rng.chisquare(2, n) / 2)  # Rayleigh errors of per-sample scale
    w = np.array(fit_sigma_weights(x, err))
    sigma = np.exp(x @ w)
    assert np.mean(err <= sigma) == pytest.approx(0.68, abs=0.01)
    assert w[1] == pytest.approx(1.0, abs=0.25)  # it found the scale feature


def test_fit_sigma_weights_with_two_sigma_coverage():
    rng = np.random.default_rng(5)
    n = 600
    scale = rng.uniform(2, 20, n)
    x = np.c_[np.ones(n), np.log(scale), rng.normal(size=(n, 8))]
    # heavier-tailed than Rayleigh: per-sample scale known only roughly
    err = scale * np.exp(rng.normal(0, 0.5, n)) * np.sqrt(rng.chisquare(2, n) / 2)
    w = np.array(fit_sigma_weights(x, err, coverage_2sigma=0.95))
    sigma = np.exp(x @ w)
    assert np.mean(err <= sigma) == pytest.approx(0.68, abs=0.01)
    assert np.mean(err <= 2 * sigma) == pytest.approx(0.95, abs=0.03)
