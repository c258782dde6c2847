import numpy as np
import pytest

from deixis.errors import InputError
from deixis.estimate import estimate_hand_direction
from deixis.outputs.records import hand_direction_to_json
from deixis.synth import render_pointing_scene


@pytest.fixture(scope="module")
def close_scene():
    return render_pointing_scene(seed=21, band="close", form="one_finger")


def _axis_err(a, b):
    return np.degrees(np.arccos(min(1.0, abs(float(a @ b)))))


def test_end_to_end_on_rendered_frame(close_scene):
    s = close_scene
    res = estimate_hand_direction(s.frame, s.truth.hand_box, human_box=s.truth.person_box)
    assert res.estimate.ok, res.estimate.reason
    assert res.segment.ok and res.human_segment is not None and res.human_segment.ok
    assert np.linalg.norm(res.estimate.direction) == pytest.approx(1.0)
    assert res.estimate.sign_resolved
    assert set(res.timing_ms) == {"segment", "human", "direction", "total"}
    # most of the segment lies on the rendered pointing hand or its forearm
    uv = res.segment.pixels_uv
    names = np.array(s.part_names + ("",), dtype=object)[s.part_labels[uv[:, 1], uv[:, 0]]]
    arm = s.truth.hand.arm
    on_arm = np.mean([n.startswith(f"p0/{arm}_") for n in names])
    assert on_arm > 0.9


def test_human_centre_given_directly(close_scene):
    s = close_scene
    center = s.truth.people[0].center
    res = estimate_hand_direction(s.frame, s.truth.hand_box, human_center=center)
    assert res.human_segment is None and np.allclose(res.human_center, center)
    assert res.estimate.sign_resolved


def test_no_depth_in_box_fails_with_reason(close_scene):
    s = close_scene
    from deixis.frame import RGBDFrame

    depth = s.frame.depth.copy()
    b = s.truth.hand_box
    depth[b.y0 : b.y1, b.x0 : b.x1] = 0
    frame = RGBDFrame(s.frame.color, depth, s.frame.camera)
    res = estimate_hand_direction(frame, b)
    assert not res.estimate.ok
    assert hand_direction_to_json(res)["reason"].startswith("segmentation: no valid depth")


def test_box_outside_image(close_scene):
    with pytest.raises(InputError, match="hand_box .* lies outside the image"):
        estimate_hand_direction(close_scene.frame, (700, 10, 720, 30))


def test_json_keys(close_scene):
    s = close_scene
    d = hand_direction_to_json(estimate_hand_direction(s.frame, s.truth.hand_box, human_box=s.truth.person_box))
    for key in ("status", "reason", "direction", "origin", "sign_resolved", "bound_deg", "points",
                "time_ms", "hand_box", "timing_ms"):
        assert key in d


def test_index_keypoints_fix_finger_sign_and_sigma():
    s = render_pointing_scene(seed=23, band="close", form="one_finger")  # 36 deg off the camera
    h = s.truth.hand
    kp = s.truth.people[h.person].keypoints_px
    res = estimate_hand_direction(s.frame, h.hand_box, index_mcp_px=kp[f"{h.arm}_index_mcp"],
                                  index_tip_px=kp[f"{h.arm}_index_tip"])
    e = res.estimate
    assert e.ok and e.method == "keypoint_refined" and e.sign_source == "keypoints"
    assert _axis_err(e.direction, h.direction) < 10.0 and float(e.direction @ h.direction) > 0
    assert res.sigma_deg == e.sigma_deg and res.sigma_deg > 0 and isinstance(res.uncertain, bool)
    d = hand_direction_to_json(res)
    assert {"sigma_deg", "uncertain", "uncertain_reasons", "angle_to_los_deg"} <= set(d)


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"index_mcp_px": (1.0, 2.0)}, "give both index_mcp_px and index_tip_px"),
    ({"index_mcp_px": (1.0, 2.0, 3.0), "index_tip_px": (1.0, 2.0)}, r"index_mcp_px must be a finite \(u, v\)"),
    ({"index_mcp_px": (np.nan, 2.0), "index_tip_px": (1.0, 2.0)}, "index_mcp_px must be a finite"),
    ({"method": "pca", "n2": 3}, "direction method 'pca' has no parameter 'n2'"),
])
def test_bad_keypoints_and_parameters_raise_before_work(close_scene, kwargs, match):
    with pytest.raises(InputError, match=match):
        estimate_hand_direction(close_scene.frame, close_scene.truth.hand_box, **kwargs)
