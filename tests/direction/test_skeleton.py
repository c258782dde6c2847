import math

import numpy as np
import pytest

from deixis.direction.skeleton import (
    Ray,
    arm_is_pointing,
    elbow_angle_deg,
    fuse_rays,
    hand_ray,
    orient_like,
    skeleton_ray,
)
from deixis.errors import InputError

J = {
    "nose": np.array([0.1, 0.0, 1.6]), "right_eye": np.array([0.08, -0.03, 1.67]),
    "right_shoulder": np.array([0.0, -0.2, 1.45]), "right_elbow": np.array([0.3, -0.2, 1.45]),
    "right_wrist": np.array([0.57, -0.2, 1.45]), "right_index_tip": np.array([0.75, -0.2, 1.45]),
    "left_shoulder": np.array([0.0, 0.2, 1.45]), "left_elbow": np.array([0.0, 0.25, 1.15]),
    "left_wrist": np.array([0.0, 0.25, 0.9]),
}


@pytest.mark.parametrize("model", ["shoulder_wrist", "elbow_wrist", "wrist_fingertip"])
def test_pair_models(model):
    r = skeleton_ray(J, model, "right")
    assert r.direction == pytest.approx([1.0, 0, 0]) and r.arm == "right" and r.sigma_rad > 0


def test_head_and_eye_models_and_missing_joints():
    assert skeleton_ray(J, "head_wrist", "right").origin == pytest.approx(J["nose"])
    assert skeleton_ray(J, "eye_fingertip", "right").origin == pytest.approx(J["right_eye"])
    assert skeleton_ray(J, "eye_fingertip", "left") is None  # no left fingertip
    with pytest.raises(InputError, match="unknown skeleton ray model"):
        skeleton_ray(J, "nose_knee", "right")


def test_elbow_angle_and_pointing():
    assert elbow_angle_deg(J, "right") == pytest.approx(0.0, abs=1e-6)
    ok, theta = arm_is_pointing(J, "right")
    assert ok and theta == pytest.approx(0.0, abs=1e-6)
    hanging, _ = arm_is_pointing(J, "left")
    assert not hanging
    bent = dict(J, right_elbow=np.array([0.2, -0.2, 1.2]))
    assert elbow_angle_deg(bent, "right") > 40 and not arm_is_pointing(bent, "right")[0]


def test_fusion_weights_by_uncertainty():
    a = Ray(np.zeros(3), np.array([1.0, 0, 0]), "hand_geometry", "right", math.radians(2))
    b = Ray(np.ones(3), np.array([0.0, 1.0, 0]), "shoulder_wrist", "right", math.radians(20))
    f = fuse_rays([a, b])
    assert f.direction[0] > 0.98 and f.sigma_rad < a.sigma_rad
    assert f.origin == pytest.approx(np.zeros(3))
    f2 = fuse_rays([Ray(a.origin, a.direction, "h", "right", math.radians(30)), Ray(b.origin, b.direction, "s", "right", math.radians(2))])
    assert f2.direction[1] > 0.98


def test_orient_like_takes_the_sign_from_the_reference():
    hand = Ray(np.zeros(3), np.array([-1.0, 0, 0]), "hand_geometry", "right", 0.1)
    arm = Ray(np.ones(3), np.array([0.8, 0.6, 0]), "shoulder_wrist", "right", 0.2)
    flipped = orient_like(hand, arm)
    assert flipped.direction == pytest.approx([1.0, 0, 0])
    assert flipped.origin == pytest.approx(np.zeros(3)) and flipped.sigma_rad == 0.1
    assert flipped.model == "hand_geometry"
    assert orient_like(flipped, arm) is flipped
    assert orient_like(hand, None) is hand


def test_hand_ray_to_world():
    cam2world = np.eye(4)
    cam2world[:3, :3] = [[0, 0, 1], [-1, 0, 0], [0, -1, 0]]
    cam2world[:3, 3] = [0, 0, 0.7]
    r = hand_ray(np.array([0, 0, 1.0]), np.array([0, 0, 2.0]), cam2world, "right", 3.0, end_on_deg=0.0)
    assert r.direction == pytest.approx([1.0, 0, 0]) and r.origin == pytest.approx([2.0, 0, 0.7])
    assert r.sigma_rad == pytest.approx(math.radians(math.hypot(1.0, 6.0)))
    # along the line of sight (what depth noise gives a distant hand): uninformative
    assert hand_ray(np.array([0, 0, 1.0]), np.array([0, 0, 2.0]), cam2world, "right", 3.0).sigma_rad == pytest.approx(
        math.radians(30.0))
    assert hand_ray(np.array([0, 0, 1.0]), np.zeros(3), cam2world, "right", 90.0).sigma_rad == pytest.approx(
        math.radians(math.hypot(30.0, 6.0)))


def test_hand_ray_takes_the_estimates_sigma():
    import math

    from deixis.direction.skeleton import fuse_rays, hand_ray

    eye = np.eye(4)
    r = hand_ray(np.array([1.0, 0, 0]), np.zeros(3), eye, "right", bound_deg=3.0, sigma_deg=12.0)
    assert r.sigma_rad == pytest.approx(math.radians(12.0))
    old = hand_ray(np.array([1.0, 0, 0]), np.zeros(3), eye, "right", bound_deg=3.0)
    assert old.sigma_rad == pytest.approx(math.hypot(math.radians(1.0), math.radians(6.0)))
    # a confident hand ray dominates a vague one in the fused ray
    vague = hand_ray(np.array([0.0, 1.0, 0]), np.zeros(3), eye, "right", bound_deg=3.0, sigma_deg=40.0)
    fused = fuse_rays([r, vague])
    assert fused.direction[0] > 0.9
