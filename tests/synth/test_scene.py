import numpy as np
import pytest

from deixis.camera import project_points
from deixis.synth import BANDS, distance_band, render, render_pointing_scene, sample_scene
from deixis.synth.primitives import Box3, Capsule, Ellipsoid, Plane3, Sphere, raycast


def test_deterministic():
    a = render_pointing_scene(seed=5)
    b = render_pointing_scene(seed=5)
    assert np.array_equal(a.frame.depth, b.frame.depth)
    assert np.array_equal(a.frame.color, b.frame.color)
    assert np.allclose(a.truth.hand.direction, b.truth.hand.direction)


@pytest.mark.parametrize("band", sorted(BANDS))
def test_band_and_ground_truth_consistent(band):
    s = render_pointing_scene(seed=9, band=band)
    h = s.truth.hand
    assert h.band == band and BANDS[band][0] <= h.distance_m <= BANDS[band][1] + 0.1
    assert np.linalg.norm(h.direction) == pytest.approx(1.0)
    # the hand point lies on the rendered (noise-free) hand surface
    u, v = np.rint(project_points(h.hand_point[None], s.frame.camera.intrinsics)[0]).astype(int)
    name = s.part_names[s.part_labels[v, u]]
    assert name.startswith(f"p{h.person}/{h.arm}_hand")
    assert s.ideal_depth[v, u] == pytest.approx(h.hand_point[2], abs=1e-3)
    # the direction is the finger axis: from the knuckle to the tip
    assert np.allclose(h.direction, (h.fingertip - h.mcp) / np.linalg.norm(h.fingertip - h.mcp), atol=0.02)
    # the hand box holds the visible hand
    assert s.truth.hand_box.contains(u, v)
    # camera-frame and world-frame directions agree through the pose
    assert np.allclose(s.frame.camera.cam2world[:3, :3] @ h.direction, h.direction_world)


def test_keypoints_reported():
    s = render_pointing_scene(seed=12, band="distant")
    p = s.truth.people[0]
    for k in ("left_shoulder", "right_elbow", "right_wrist", "nose", "left_eye", "right_index_tip"):
        assert k in p.keypoints_world and k in p.keypoints_px
    assert p.keypoints_world["head"][2] > p.keypoints_world["left_hip"][2] > 0.5


def test_noise_free_render_and_sensor_artefacts():
    spec = sample_scene(np.random.default_rng(3), band="far")
    clean = render(spec, noise=False)
    noisy = render(spec)
    assert np.array_equal(clean.frame.depth, clean.ideal_depth)
    both = (clean.frame.depth > 0) & (noisy.frame.depth > 0)
    diff = noisy.frame.depth[both] - clean.frame.depth[both]
    assert 0.001 < np.median(np.abs(diff)) < 0.05
    assert (noisy.frame.depth == 0).sum() > (clean.frame.depth == 0).sum()


def test_distance_band():
    assert [distance_band(x) for x in (0.7, 2.0, 3.0, 4.5, 5.0)] == ["close", "far", "distant", "distant", "out"]


def test_primitives_against_closed_forms(intr):
    shapes = [
        Sphere(np.array([0.0, 0, 2.0]), 0.1),
        Capsule(np.array([-0.5, 0.3, 3.0]), np.array([0.5, 0.3, 3.0]), 0.05),
        Ellipsoid(np.array([0.5, -0.3, 2.5]), np.eye(3), np.array([0.1, 0.05, 0.2])),
        Box3(np.array([-0.5, -0.3, 2.5]), np.eye(3), np.array([0.1, 0.1, 0.1])),
        Plane3(np.array([0, 0, 5.0]), np.array([0, 0, 1.0])),
    ]
    hit = raycast(shapes, intr)
    assert hit.depth[240, 320] == pytest.approx(1.9, abs=1e-4)
    assert hit.shape_index[240, 320] == 0
    u, v = project_points(np.array([[0, 0.3, 2.95]]), intr)[0].round().astype(int)
    assert hit.shape_index[v, u] == 1 and hit.depth[v, u] == pytest.approx(2.95, abs=2e-3)
    u, v = project_points(np.array([[0.5, -0.3, 2.3]]), intr)[0].round().astype(int)
    assert hit.depth[v, u] == pytest.approx(2.3, abs=2e-3)
    u, v = project_points(np.array([[-0.5, -0.3, 2.4]]), intr)[0].round().astype(int)
    assert hit.depth[v, u] == pytest.approx(2.4, abs=1e-6)
    assert hit.depth[5, 5] == pytest.approx(5.0, abs=1e-5)
    # normals are unit and face the camera
    n = hit.normals[hit.shape_index >= 0]
    assert np.allclose(np.linalg.norm(n, axis=1), 1.0, atol=1e-5)
    assert (np.einsum("ij,ij->i", n, hit.rays[hit.shape_index >= 0]) < 1e-6).all()
