"""The arm decision: postures, the hand as evidence (not a gate), reach, hysteresis."""

import numpy as np

from deixis.recognition import ArmDecider, arm_features, decide

DOWN = np.array([0.0, 1.0, 0.0])  # camera frame: image down


def _joints(wrist, elbow, shoulder=(0.2, 0.0, 2.0), hip=(0.15, 0.5, 2.0)):
    return {"right_shoulder": np.array(shoulder, float), "right_elbow": np.array(elbow, float),
            "right_wrist": np.array(wrist, float), "right_hip": np.array(hip, float),
            "left_shoulder": np.array([-0.15, 0.0, 2.0]), "left_hip": np.array([-0.1, 0.5, 2.0])}


def _f(wrist, elbow, **kw):
    toward = -np.array([0.0, 0.0, 1.0])
    return arm_features(_joints(wrist, elbow, **kw), "right", image_down=DOWN, toward_camera=toward)


def test_hanging_arm_is_not_pointing_even_with_a_pointing_hand():
    f = _f((0.2, 0.55, 2.0), (0.2, 0.28, 2.0))  # straight, hanging
    assert f.bend_deg < 5 and f.lift_deg < 5
    assert not decide(f).pointing
    st = decide(f, 0.99)  # a resting hand classified "pointing" is not a point
    assert not st.pointing and "arm down" in st.why


def test_resting_forearm_on_the_knee_is_not_pointing():
    # seated: upper arm down, forearm forward onto the thigh
    f = _f((0.25, 0.45, 1.7), (0.2, 0.3, 2.0))
    assert f.lift_deg < 40
    assert not decide(f, 0.9).pointing


def test_straight_raised_arm_points_with_a_closed_hand():
    f = _f((0.75, -0.1, 2.0), (0.47, -0.05, 2.0))  # sideways, slightly up
    assert f.extension > 0.95 and f.lift_deg > 90
    st = decide(f, 0.0)  # closed hand: the thesis' rule, still a point
    assert st.pointing and "extended arm" in st.why


def test_pointing_at_the_camera_is_found_in_depth():
    f = _f((0.25, 0.05, 1.45), (0.22, 0.03, 1.72))  # foreshortened in the image, plain in depth
    assert f.forward_m > 0.5
    assert decide(f).pointing


def test_bent_raised_arm_needs_the_hand():
    f = _f((0.45, -0.45, 1.9), (0.48, -0.05, 1.95))  # upper arm out, forearm up (pointing up)
    assert 0.65 <= f.extension < 0.85 and f.lift_deg > 55, (f.extension, f.lift_deg)
    assert decide(f, 0.97).pointing
    assert not decide(f, 0.02).pointing  # an open hand raised: waving, not pointing
    assert decide(f).pointing  # no hand seen: the raised bent arm alone


def test_hand_folded_at_the_shoulder_is_not_pointing():
    f = _f((0.25, -0.05, 1.9), (0.45, 0.2, 1.95))
    assert f.extension < 0.45
    assert not decide(f, 0.99).pointing


def test_wrist_out_of_reach_is_not_trusted():
    f = _f((1.3, 0.0, 2.0), (0.7, 0.0, 2.0))
    st = decide(f, 0.99)
    assert not st.pointing and "out of reach" in st.why


def test_hysteresis_keeps_a_point_through_a_weak_frame():
    dec = ArmDecider(on=0.55, off=0.45)
    f = _f((0.45, -0.45, 1.9), (0.48, -0.05, 1.95))  # bent raised: 0.6 + 0.35 * (2p - 1)
    assert not dec.update(0, "right", f, 0.35).pointing  # 0.495: below on
    assert dec.update(0, "right", f, 0.9).pointing
    assert dec.update(0, "right", f, 0.4).pointing  # 0.53: kept above off
    assert not dec.update(0, "right", f, 0.1).pointing  # 0.32: ends
    assert not dec.update(0, "right", None).pointing


def test_arms_spread_to_both_sides_are_not_pointing():
    dec = ArmDecider()
    j = _joints((0.75, 0.0, 2.0), (0.47, 0.0, 2.0))
    j["left_elbow"], j["left_wrist"] = np.array([-0.42, 0.0, 2.0]), np.array([-0.7, 0.0, 2.0])
    feats = {a: arm_features(j, a, image_down=DOWN) for a in ("left", "right")}
    left, right = dec.update_person(0, feats, {"left": None, "right": None})
    assert not left.pointing and not right.pointing and "spread" in right.why
    # an index finger on one hand keeps that arm
    left, right = dec.update_person(0, feats, {"left": 0.1, "right": 0.95})
    assert right.pointing and not left.pointing


def test_straight_arm_pointing_down_away_from_the_body_needs_an_index_finger():
    j = _joints((0.55, 0.45, 2.0), (0.38, 0.23, 2.0))  # down and out to the side
    j["right_knee"] = np.array([0.15, 0.9, 1.7])
    f = arm_features(j, "right", image_down=DOWN)
    assert 25 <= f.lift_deg < 40 and f.body_gap_m > 0.2, (f.lift_deg, f.body_gap_m)
    assert decide(f, 0.95).pointing
    assert not decide(f).pointing and not decide(f, 0.3).pointing
    # the same arm with its hand on the thigh is resting, index finger or not
    j["right_wrist"] = np.array([0.2, 0.6, 1.85])
    j["right_elbow"] = np.array([0.3, 0.3, 2.0])
    f2 = arm_features(j, "right", image_down=DOWN)
    assert not decide(f2, 0.95).pointing
