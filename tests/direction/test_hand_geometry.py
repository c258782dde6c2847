import math

import numpy as np
import pytest

from deixis.direction.hand_geometry import (
    DIRECTION_METHODS,
    estimate_direction,
    plane_sweep_paper,
    plane_sweep_reference,
    principal_axes,
    register_method,
    thin_end_sign,
)
from deixis.errors import InputError
from deixis.outputs.records import estimate_to_json
from tests.conftest import make_hand_cloud

HUMAN = np.array([-0.5, 0.2, 1.3])  # behind the fist: the finger points away from the human


def _angle(a, b):
    return math.degrees(math.acos(min(1.0, abs(float(a @ b)) / np.linalg.norm(a) / np.linalg.norm(b))))


def _random_rotation(rng):
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    return q * np.sign(np.linalg.det(q))


@pytest.mark.parametrize("method", ["plane_sweep", "plane_sweep_ref", "distal_line"])
def test_refined_methods_beat_pca_on_one_finger_hand(method):
    rng = np.random.default_rng(7)
    errs, pca = [], []
    for _ in range(20):
        pts = make_hand_cloud(rng, noise_m=0.002)
        est = estimate_direction(pts, method=method, human_center=HUMAN)
        assert est.ok, est.reason
        errs.append(_angle(est.direction, np.array([1.0, 0, 0])))
        pca.append(_angle(estimate_direction(pts, method="pca").direction, np.array([1.0, 0, 0])))
    assert np.mean(errs) < np.mean(pca)
    assert np.mean(errs) < 6.0


@pytest.mark.parametrize("method", sorted(DIRECTION_METHODS))
def test_rotation_invariance(method):
    """Rotating the hand and the human about the camera rotates the estimate with them.

    (With a distance-dependent noise model ``distal_line`` rightly depends on where the hand is
    relative to the camera, so the constant model is used here.)
    """
    rng = np.random.default_rng(3)
    pts = make_hand_cloud(rng, noise_m=0.001)
    ref = estimate_direction(pts, method=method, human_center=HUMAN, noise="constant")
    for _ in range(5):
        r = _random_rotation(rng)
        c = np.zeros(3)
        rot = (pts - c) @ r.T + c
        est = estimate_direction(rot, method=method, human_center=(HUMAN - c) @ r.T + c,
                                 noise="constant")
        assert est.ok
        assert float(est.direction @ (r @ ref.direction)) == pytest.approx(1.0, abs=1e-6)
        assert np.allclose(est.origin, (ref.origin - c) @ r.T + c, atol=1e-9)


def test_sign_from_human_and_fallback():
    pts = make_hand_cloud(np.random.default_rng(1))
    est = estimate_direction(pts, human_center=HUMAN)
    assert est.sign_resolved and est.sign_source == "human" and est.direction[0] > 0.9
    # human on the finger side: the seed's rule flips the direction
    est2 = estimate_direction(pts, human_center=np.array([0.6, 0.0, 1.0]))
    assert est2.direction[0] < -0.9
    # no human: the thin end (the finger) is the pointing end, flagged unresolved
    est3 = estimate_direction(pts)
    assert not est3.sign_resolved and est3.sign_source == "thin_end" and est3.direction[0] > 0.9


def test_thin_end_sign_undecided_for_symmetric_rod():
    rng = np.random.default_rng(0)
    rod = np.c_[rng.uniform(-0.1, 0.1, 500), rng.normal(0, 0.01, (500, 2))]
    assert thin_end_sign(rod, np.array([1.0, 0, 0]), rod.mean(0)) == 0.0


@pytest.mark.parametrize(
    ("points", "reason"),
    [
        (np.zeros((0, 3)), "too few points"),
        (np.ones((5, 3)), "too few points"),
        (np.ones((50, 3)), "coincide"),
    ],
)
def test_degenerate_segments_fail_with_reason(points, reason):
    est = estimate_direction(points)
    assert not est.ok and reason in est.reason
    assert est.direction is None


def test_isotropic_cloud_has_no_axis():
    rng = np.random.default_rng(2)
    ball = rng.normal(size=(4000, 3))
    ball /= np.linalg.norm(ball, axis=1, keepdims=True)
    est = estimate_direction(ball * 0.05 + [0, 0, 1])
    assert not est.ok and "no dominant axis" in est.reason


def test_flat_disc_has_no_axis():
    rng = np.random.default_rng(4)
    r, a = np.sqrt(rng.random(5000)) * 0.05, rng.uniform(0, 2 * np.pi, 5000)
    disc = np.c_[r * np.cos(a), r * np.sin(a), np.zeros(5000)] + [0, 0, 1]
    est = estimate_direction(disc)
    assert not est.ok and "no dominant axis" in est.reason


def test_bad_points_raise():
    with pytest.raises(InputError, match=r"shape \(N, 3\)"):
        estimate_direction(np.zeros((10, 2)))
    with pytest.raises(InputError, match="finite"):
        estimate_direction(np.full((10, 3), np.nan))
    with pytest.raises(InputError, match="unknown direction method 'magic'; expected one of"):
        estimate_direction(np.zeros((20, 3)), method="magic")


def test_paper_sweep_selects_the_finger():
    rng = np.random.default_rng(5)
    pts = make_hand_cloud(rng, n_finger=300, n_fist=700)
    _, _, axes = principal_axes(pts)
    mask = plane_sweep_paper(pts, axes)
    finger = np.zeros(len(pts), bool)
    finger[:300] = True
    # most selected points are finger points, and most finger points beyond the fist are in
    assert (mask & finger).sum() / mask.sum() > 0.5


def test_reference_sweep_retries_when_too_few_points():
    rng = np.random.default_rng(6)
    pts = make_hand_cloud(rng, n_finger=20, n_fist=60)
    _, _, axes = principal_axes(pts)
    mask, notes = plane_sweep_reference(pts, axes, min_refined_points=40)
    assert notes and notes[0].startswith("retry 1")
    mask2, notes2 = plane_sweep_reference(pts, axes, min_refined_points=1)
    assert notes2 == [] and mask2.sum() >= 1


def test_result_fields_and_bounds():
    pts = make_hand_cloud(np.random.default_rng(8), noise_m=0.003)
    est = estimate_direction(pts, human_center=HUMAN)
    d = estimate_to_json(est)
    assert d["status"] == "ok" and d["reason"] == ""
    assert np.linalg.norm(d["direction"]) == pytest.approx(1.0)
    assert d["points"] == est.points_used > 0 and d["segment_points"] == 1000
    assert 0 < d["bound_seed_deg"] <= d["bound_deg"] < 90 and d["bound_informative"]
    assert est.eigenvalues[0] >= est.eigenvalues[1] >= est.eigenvalues[2]
    fixed = estimate_direction(pts, human_center=HUMAN, sigma_star_m=0.0335)
    assert fixed.sigma_star_m == 0.0335 and fixed.bound_deg > est.bound_deg


def test_custom_method_callable_and_registry():
    pts = make_hand_cloud(np.random.default_rng(9))

    def finger_only(points, axes, **_):
        return points[:, 0] > 0, ["kept x > 0"]

    est = estimate_direction(pts, method=finger_only, human_center=HUMAN)
    assert est.method == "finger_only" and est.notes == ("kept x > 0",)
    assert _angle(est.direction, np.array([1.0, 0, 0])) < 2.0
    register_method("finger_only_test", finger_only)
    try:
        assert estimate_direction(pts, method="finger_only_test").ok
    finally:
        DIRECTION_METHODS.pop("finger_only_test")


def test_a_non_finite_line_is_a_failure_not_nan():
    """A method whose line is not finite gives a failed estimate with a reason (no NaN out)."""
    pts = make_hand_cloud(np.random.default_rng(9))

    def broken_line(points, axes, **_):
        return np.ones(len(points), bool), [], np.array([np.nan, 0.0, 1.0])

    with np.errstate(invalid="ignore"):
        est = estimate_direction(pts, method=broken_line)
    assert est.status == "failed" and est.direction is None and est.origin is None
    assert est.reason.startswith("the estimate's direction is not finite")
    d = estimate_to_json(est)
    assert d["direction"] is None and d["origin"] is None and d["segment_points"] == len(pts)


def test_eigh_sym_equals_numpy():
    from deixis.direction.axes import eigh_sym

    rng = np.random.default_rng(3)
    for m in (2, 3):
        for _ in range(200):
            q = rng.normal(size=(int(rng.integers(m, 60)), m)) * rng.uniform(1e-3, 1.0, m)
            w, v = eigh_sym(q.T @ q)
            w0, v0 = np.linalg.eigh(q.T @ q)
            assert np.array_equal(w, w0) and np.array_equal(v, v0)
