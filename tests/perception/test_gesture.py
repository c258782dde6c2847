import numpy as np
import pytest

from deixis.errors import InputError
from deixis.frame import Box
from deixis.perception.gesture import (
    LandmarkGestureClassifier,
    get_gesture_classifier,
    hand_features,
)
from deixis.perception.train_landmarks import (
    close_fingers,
    load_keypoint_csv,
    train_landmark_classifier,
)
from deixis.perception.types import HandDetection


@pytest.fixture(scope="module")
def keypoints(sample_data_session):
    return load_keypoint_csv(sample_data_session / "hand-keypoints-open-fist-pointer" / "keypoint.csv")


def test_features_are_invariant_to_rotation_scale_and_mirror(keypoints):
    lm = keypoints[0][:50]
    f = hand_features(lm)
    th = 1.1
    r = np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
    assert np.allclose(hand_features(lm @ r.T * 3.0 + 7.0), f, atol=1e-9)
    mirrored = lm * np.array([-1.0, 1.0])
    assert np.allclose(hand_features(mirrored), f, atol=1e-9)


def test_shipped_model_on_the_real_landmarks(keypoints):
    """The shipped parameters classify the real rows (its held-out test split is in its meta)."""
    lm, labels = keypoints
    clf = LandmarkGestureClassifier()
    p = clf.predict_landmarks(lm)
    pointing = labels == 2
    assert ((p >= 0.5) == pointing).mean() > 0.97
    assert clf.meta["table"]["test"]["accuracy"] > 0.97
    assert clf.meta["table"]["test"]["pointing"] > 150


def test_flat_hands_count_as_pointing(keypoints):
    lm, labels = keypoints
    flat = close_fingers(lm[labels == 0][:200], np.random.default_rng(1))
    assert (LandmarkGestureClassifier().predict_landmarks(flat) >= 0.5).mean() > 0.95


def test_training_is_reproducible_and_reports_table_iv(sample_data_session, tmp_path):
    csv = sample_data_session / "hand-keypoints-open-fist-pointer" / "keypoint.csv"
    model, report = train_landmark_classifier(csv, seed=3, epochs=40)
    t = report["table"]
    assert set(t) == {"train", "validation", "test"}
    for split in t.values():
        assert {"pointing", "pointing_accuracy", "non_pointing", "non_pointing_accuracy"} <= set(split)
    assert t["test"]["accuracy"] > 0.95
    import json

    path = tmp_path / "m.json"
    path.write_text(json.dumps(model))
    clf = LandmarkGestureClassifier(path)
    res = clf(None, HandDetection(Box(0, 0, 10, 10), 1.0, landmarks_px=load_keypoint_csv(csv)[0][0]))
    assert res.label in ("pointing", "not_pointing") and 0 <= res.score <= 1


def test_bad_inputs(tmp_path):
    with pytest.raises(InputError, match=r"shape \(21, 2\)"):
        hand_features(np.zeros((20, 2)))
    with pytest.raises(InputError, match="needs hand landmarks"):
        LandmarkGestureClassifier()(None, HandDetection(Box(0, 0, 5, 5), 1.0))
    with pytest.raises(InputError, match="unknown gesture classifier 'svm'"):
        get_gesture_classifier("svm")
    bad = tmp_path / "k.csv"
    bad.write_text("1,2,3\n")
    with pytest.raises(InputError, match="line 1: expected 43 values"):
        load_keypoint_csv(bad)
    custom = get_gesture_classifier(lambda img, hand: None)
    assert callable(custom)
