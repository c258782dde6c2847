"""Property-based tests (hypothesis) on the geometric core."""

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from deixis.camera import Intrinsics, points_from_depth, project_points
from deixis.direction.hand_geometry import DIRECTION_METHODS, estimate_direction
from deixis.segment import segment_box
from deixis.targets import Plane, intersect_plane

SETTINGS = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])

intrinsics = st.builds(
    Intrinsics,
    fx=st.floats(100, 2000), fy=st.floats(100, 2000), cx=st.floats(0, 64), cy=st.floats(0, 48),
    width=st.integers(8, 64), height=st.integers(8, 48),
)
unit = arrays(np.float64, 3, elements=st.floats(-1, 1)).filter(lambda v: np.linalg.norm(v) > 0.1)


@SETTINGS
@given(intrinsics, st.sampled_from(["z", "range"]), st.integers(0, 2**31 - 1))
def test_back_projection_round_trip(intr, encoding, seed):
    rng = np.random.default_rng(seed)
    depth = rng.uniform(0.2, 10.0, intr.shape).astype(np.float32)
    depth[rng.random(intr.shape) < 0.2] = 0
    pts, uv = points_from_depth(depth, intr, encoding=encoding)
    assert np.all(np.isfinite(pts))
    assert np.allclose(project_points(pts, intr), uv, atol=1e-5)


@SETTINGS
@given(arrays(np.float64, 3, elements=st.floats(-5, 5)), unit, arrays(np.float64, 3, elements=st.floats(-5, 5)), unit)
def test_ray_plane_hit_is_on_both_or_explained(origin, direction, point, normal):
    plane = Plane("p", point, normal / np.linalg.norm(normal))
    h = intersect_plane(origin, direction, plane)
    if h.point is None:
        assert h.reason in ("ray parallel to the plane", "plane is behind the ray's origin")
    else:
        assert np.all(np.isfinite(h.point)) and h.t > 0
        assert abs(float((h.point - plane.point) @ plane.normal)) < 1e-6 * max(1.0, h.t)
        d = direction / np.linalg.norm(direction)
        assert np.allclose(h.point, origin + h.t * d, atol=1e-6 * max(1.0, h.t))


def _cloud(seed, n):
    rng = np.random.default_rng(seed)
    t = rng.uniform(0, 0.09, n)
    finger = np.c_[t, rng.normal(0, 0.008, n), rng.normal(0, 0.008, n)]
    fist = np.c_[rng.uniform(-0.09, 0, 2 * n), rng.uniform(-0.045, 0.02, 2 * n), rng.uniform(-0.03, 0.03, 2 * n)]
    return np.r_[finger, fist] + [0, 0, 1.0]


@SETTINGS
@given(st.integers(0, 2**31 - 1), st.integers(0, 400), st.sampled_from(sorted(DIRECTION_METHODS)))
def test_direction_is_unit_or_an_explicit_failure(seed, n, method):
    pts = _cloud(seed, n) if n else np.zeros((0, 3))
    est = estimate_direction(pts, method=method, human_center=np.array([-0.5, 0.2, 1.3]))
    if est.ok:
        assert np.all(np.isfinite(est.direction)) and abs(np.linalg.norm(est.direction) - 1) < 1e-9
        assert np.all(np.isfinite(est.origin)) and 0 <= est.bound_deg <= 90
    else:
        assert est.reason and est.direction is None


@SETTINGS
@given(st.integers(0, 2**31 - 1), st.sampled_from(["pca", "plane_sweep", "plane_sweep_ref"]))
def test_direction_rotates_with_the_input(seed, method):
    rng = np.random.default_rng(seed)
    pts = _cloud(seed, 150)
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    q *= np.sign(np.linalg.det(q))
    human = np.array([-0.5, 0.2, 1.3])
    a = estimate_direction(pts, method=method, human_center=human, noise="constant")
    b = estimate_direction(pts @ q.T, method=method, human_center=q @ human, noise="constant")
    assert a.ok == b.ok
    if a.ok:
        assert float(b.direction @ (q @ a.direction)) > 1 - 1e-6


@SETTINGS
@given(st.integers(0, 2**31 - 1), st.floats(0.01, 0.2))
def test_segmentation_never_fails_loudly(seed, threshold):
    rng = np.random.default_rng(seed)
    intr = Intrinsics(300, 300, 20, 15, 40, 30)
    depth = rng.choice([0.0, 1.0, 1.02, 2.5, np.nan], size=intr.shape).astype(np.float32)
    x0, y0 = int(rng.integers(0, 39)), int(rng.integers(0, 29))
    box = (x0, y0, int(rng.integers(x0 + 1, 41)), int(rng.integers(y0 + 1, 31)))
    seg = segment_box(depth, intr, box, threshold_m=threshold, min_points=int(rng.integers(1, 20)))
    if seg.ok:
        u, v = seg.pixels_uv[:, 0], seg.pixels_uv[:, 1]
        assert np.all((u >= box[0]) & (u < box[2]) & (v >= box[1]) & (v < box[3]))
        assert np.all(np.isfinite(seg.points_cam)) and len(seg.points_cam) >= seg.min_points
    else:
        assert seg.reason
