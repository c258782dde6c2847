import numpy as np
import pytest

from deixis.lift import keypoint_depth, lift_keypoints
from deixis.synth import render_pointing_scene


def test_lifted_keypoints_match_the_generators_3d_truth():
    s = render_pointing_scene(seed=[8, 1], band="far")
    p = s.truth.people[0]
    names = [n for n in ("right_shoulder", "left_shoulder", "right_elbow", "left_elbow", "right_wrist",
                         "left_wrist", "nose") if p.keypoints_visible[n]]
    assert len(names) >= 4
    sk = lift_keypoints({n: p.keypoints_px[n] for n in names}, s.frame.depth_z, s.frame.camera)
    for n in names:
        assert n in sk.joints_world, sk.missing
        # the keypoint lies inside the limb: the surface is up to a limb radius nearer the camera
        assert np.linalg.norm(sk.joints_world[n] - p.keypoints_world[n]) < 0.12


def test_missing_joints_are_marked_not_invented():
    s = render_pointing_scene(seed=[8, 2])
    depth = np.zeros_like(s.frame.depth)
    sk = lift_keypoints({"nose": np.array([10.0, 10.0]), "left_wrist": np.array([-50.0, 3.0]),
                         "right_wrist": np.array([np.nan, 1.0])}, depth, s.frame.camera,
                        visibility={"nose": 0.9, "left_wrist": 0.9, "right_wrist": 0.9})
    assert sk.joints_world == {}
    assert set(sk.missing) == {"nose", "left_wrist", "right_wrist"}
    low = lift_keypoints({"nose": np.array([10.0, 10.0])}, s.frame.depth_z, s.frame.camera, visibility={"nose": 0.1})
    assert "visibility" in low.missing["nose"]


def test_wrist_in_front_of_the_torso_takes_the_near_surface():
    depth = np.full((50, 50), 2.0, np.float32)  # torso
    depth[20:30, 20:23] = 1.6  # a thin wrist in front, covering part of the patch
    assert keypoint_depth(depth, 21, 25, radius=4) == pytest.approx(1.6)
