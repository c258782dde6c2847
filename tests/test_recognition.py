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
