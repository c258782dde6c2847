"""The landmark gesture classifier: features, block split, edited shapes, training on the real
rows (figures computed here, never read back from the shipped file), abstain band."""

import json
import re

import numpy as np
import pytest

from deixis.errors import InputError
from deixis.frame import Box
from deixis.perception.classifiers import get_gesture_classifier
from deixis.perception.gesture import (
    GestureResult,
    LandmarkGestureClassifier,
    hand_features,
    label_of,
)
from deixis.perception.hand_shape import N_FEATURES, align_hand
from deixis.perception.types import HandDetection
from deixis.training.hand_edits import SHAPES, close_fingers, make_shape
from deixis.training.landmarks import (
    block_split,
    inside,
    load_keypoint_csv,
    train_landmark_classifier,
)
from tests.conftest import ROOT

# what the shipped recipe reaches on the contiguous test block (per class, the last 15% of the
# capture), computed by training here; the README's figures come from bench_gesture.py
MIN_TEST_ACCURACY = 0.92
MIN_TEST_POINTING = 0.91


@pytest.fixture(scope="module")
def csv_path(sample_data_session):
    return sample_data_session / "hand-keypoints-open-fist-pointer" / "keypoint.csv"


@pytest.fixture(scope="module")
def keypoints(csv_path):
    return load_keypoint_csv(csv_path)


@pytest.fixture(scope="module")
def trained(csv_path):
    """The shipped recipe (seed 0), trained once for this module (~12 s)."""
    return train_landmark_classifier(csv_path, seed=0)


def test_features_are_invariant_to_rotation_scale_and_mirror(keypoints):
    all_lm, labels = keypoints
    lm = all_lm[:50]
    f = hand_features(lm)
    assert f.shape == (50, N_FEATURES)
    th = 1.1
    r = np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
    assert np.allclose(hand_features(lm @ r.T * 3.0 + 7.0), f, atol=1e-9)
    mirrored = lm * np.array([-1.0, 1.0])
    assert np.allclose(hand_features(mirrored), f, atol=1e-9)
    with_z = np.concatenate([lm, np.ones((50, 21, 1))], axis=2)
    assert np.allclose(hand_features(with_z), f)
    v3 = hand_features(lm, "v3")
    assert v3.shape == (50, 2 * N_FEATURES) and np.allclose(v3[:, :N_FEATURES], f)
    assert np.allclose(hand_features(mirrored @ r.T * 3.0 + 7.0, "v3"), v3, atol=1e-9)
    v4 = hand_features(lm, "v4")  # v2 and the spread between neighbouring fingers
    assert v4.shape == (50, N_FEATURES + 8) and np.allclose(v4[:, :N_FEATURES], f)
    assert np.allclose(hand_features(mirrored @ r.T * 3.0 + 7.0, "v4"), v4, atol=1e-9)
    opened, fist = all_lm[labels == 0][:50], all_lm[labels == 1][:50]
    # index-middle tips lie further apart on open hands than on fists
    assert np.median(hand_features(opened, "v4")[:, N_FEATURES + 3]) > np.median(hand_features(fist, "v4")[:, N_FEATURES + 3])
    with pytest.raises(InputError, match="unknown hand feature set 'v9'"):
        hand_features(lm, "v9")


def test_palm_frame_undoes_an_affine_view_of_the_palm(keypoints):
    from deixis.perception.hand_shape import PALM_INDEX, PALM_PINKY, palm_frame

    lm = keypoints[0][:40]
    q = palm_frame(lm, min_ratio=0.0)  # exact (no bound on the stretch)
    assert np.allclose(q[:, 0], 0) and np.allclose(q[:, 5], PALM_INDEX) and np.allclose(q[:, 17], PALM_PINKY)
    squeeze = np.array([[0.5, 0.2], [-0.3, 1.4]])  # a palm turned out of the image plane, sheared
    assert np.allclose(palm_frame(lm @ squeeze.T + 4.0, min_ratio=0.0), q, atol=1e-6)
    flat = lm.copy()
    flat[:, 17] = flat[:, 0] + 0.5 * (flat[:, 5] - flat[:, 0])  # a palm seen edge-on: bounded
    assert np.all(np.isfinite(palm_frame(flat))) and np.abs(palm_frame(flat)).max() < 1e3


def test_squeezed_views_turn_the_hand_out_of_the_image_plane(keypoints):
    from deixis.perception.hand_shape import squeezed_views

    lm = keypoints[0][:30]
    v = squeezed_views(lm, 60.0)
    assert v.shape == (5, 30, 21, 2) and np.allclose(v[0], align_hand(lm))
    # axis 0 (across the palm): x halved (cos 60), y kept; axis 90 (along the hand): y halved
    assert np.allclose(v[1], v[0] * [0.5, 1.0]) and np.allclose(v[3], v[0] * [1.0, 0.5])
    # the 45-degree squeeze keeps lengths along its normal and halves them along its axis
    u, n = np.array([1.0, 1.0]) / np.sqrt(2), np.array([-1.0, 1.0]) / np.sqrt(2)
    assert np.allclose(v[2] @ n, v[0] @ n) and np.allclose(v[2] @ u, 0.5 * (v[0] @ u))
    # a squeeze along one axis is a stretch along the other (the features ignore scale)
    assert np.allclose(hand_features(v[1]), hand_features(v[0] * [1.0, 2.0]), atol=1e-9)
    assert np.allclose(squeezed_views(lm, 0.0), v[0][None])
    with pytest.raises(InputError, match=r"squeeze_deg must be in \[0, 90\) degrees, got 95"):
        squeezed_views(lm, 95.0)


def test_classifier_averages_over_the_squeezed_views(keypoints):
    from deixis.perception.hand_shape import squeezed_views

    lm = keypoints[0][::200]
    plain = LandmarkGestureClassifier(squeeze_deg=0.0)
    tta = LandmarkGestureClassifier(squeeze_deg=65.0)
    assert plain.squeeze_deg == 0.0 and tta.squeeze_deg == 65.0
    views = squeezed_views(lm, 65.0)
    want = np.mean([plain.predict_landmarks(view) for view in views], axis=0)
    got = tta.predict_landmarks(lm)
    assert got.shape == (len(lm),) and np.allclose(got, want)
    assert not np.allclose(got, plain.predict_landmarks(lm))  # the views do change the answer
    assert tta.predict_landmarks(lm[0]).shape == (1,)
    with pytest.raises(InputError, match=r"shape \(21, 2\) or \(N, 21, 2\), got \(20, 2\)"):
        tta.predict_landmarks(np.zeros((20, 2)))
    with pytest.raises(InputError, match="must be finite"):
        tta.predict_landmarks(np.full((21, 2), np.nan))
    with pytest.raises(InputError, match=r"squeeze_deg must be in \[0, 90\) degrees, got -5"):
        LandmarkGestureClassifier(squeeze_deg=-5.0)


def test_world_landmarks_are_seen_with_the_palm_facing_the_camera(tfjs, keypoints):
    from scipy.spatial.transform import Rotation

    from deixis.perception.hand_shape import frontal_from_world

    world = np.asarray(json.loads((tfjs / "asl_hand_3d.full.json").read_text()))[20]  # real, metres
    front = frontal_from_world(world)
    assert front.shape == (21, 2)
    for seed in range(3):  # the hand turned anyhow in 3D gives the same view, so the same features
        r = Rotation.random(random_state=seed).as_matrix()
        assert np.allclose(hand_features(frontal_from_world(world @ r.T + 0.3)), hand_features(front), atol=1e-6)
    assert frontal_from_world(np.zeros((21, 3))) is None
    assert frontal_from_world(np.full((21, 3), np.nan)) is None
    # the classifier uses them when asked to and the detector gives them
    lm = keypoints[0][0]
    clf = LandmarkGestureClassifier(use_world=True)
    with_world = clf(None, HandDetection(Box(0, 0, 1, 1), 1.0, landmarks_px=lm, landmarks_world=world))
    assert with_world.score == pytest.approx(float(clf.predict_landmarks(front)[0]))
    image_only = LandmarkGestureClassifier()(
        None, HandDetection(Box(0, 0, 1, 1), 1.0, landmarks_px=lm, landmarks_world=world))
    assert image_only.score == pytest.approx(float(clf.predict_landmarks(lm)[0]))


@pytest.mark.parametrize("test_start", [0.0, 0.425, 0.85])
def test_block_split_keeps_neighbouring_frames_on_one_side(keypoints, test_start):
    _, labels = keypoints
    sp = block_split(labels, test_start=test_start, gap=15)
    sides = {k: set(v.tolist()) for k, v in sp.items()}
    assert not (sides["train"] & sides["test"]) and not (sides["train"] & sides["validation"])
    assert not (sides["validation"] & sides["test"])
    for name in ("validation", "test"):
        for lab in (0, 1, 2):
            idx = sp[name][labels[sp[name]] == lab]
            assert np.all(np.diff(idx) == 1)  # one contiguous block per class
            assert 0.14 < len(idx) / (labels == lab).sum() < 0.16
            same = set(np.flatnonzero(labels == lab).tolist())
            near = {int(i + k) for i in (idx[0], idx[-1]) for k in range(-15, 16)} & same
            assert not (near & sides["train"])  # no training frame within 15 rows of the block
    assert 0.65 < len(sp["train"]) / len(labels) < 0.7
    # the recipe's cross-validation runs inside the rows before the default test block
    before = set(inside(labels, 0.85).tolist())
    assert not (before & set(block_split(labels).get("test").tolist()))
    assert abs(len(before) / len(labels) - 0.85) < 0.01


def test_edited_shapes_have_the_fingers_they_name(keypoints):
    lm, labels = keypoints
    pools = {c: lm[labels == c][:300] for c in (0, 1, 2)}
    rng = np.random.default_rng(0)

    def reach(q, base, tip):
        return np.median(np.linalg.norm(q[:, tip], axis=1) / np.linalg.norm(q[:, base], axis=1))

    v = make_shape("victory", 100, pools, rng)
    assert reach(v, 5, 8) > 1.5 and reach(v, 9, 12) > 1.5 and reach(v, 13, 16) < 1.1 and reach(v, 17, 20) < 1.1
    m = make_shape("middle finger", 100, pools, rng)
    assert reach(m, 9, 12) > 1.5 and reach(m, 5, 8) < 1.1
    ok = make_shape("OK", 100, pools, rng)
    assert np.median(np.linalg.norm(ok[:, 4] - ok[:, 8], axis=1)) < 0.15  # thumb tip on index tip
    ell = make_shape("L", 100, pools, rng, "test")
    d = ell[:, 4] - ell[:, 1]
    assert np.all(np.degrees(np.arctan2(d[:, 0], -d[:, 1])) > 65)  # thumb out sideways
    flat = close_fingers(lm[labels == 0][:100], rng)
    assert flat.shape == (100, 21, 2) and np.allclose(align_hand(flat), flat)
    with pytest.raises(InputError, match="unknown hand shape 'spock'"):
        make_shape("spock", 1, pools, rng)
    with pytest.raises(InputError, match="missing \\[2\\]"):
        make_shape("victory", 1, {0: pools[0], 1: pools[1]}, rng)


@pytest.mark.slow
def test_trained_model_on_the_held_out_block(trained):
    """Accuracy of a model trained here, on the contiguous test block of the real rows."""
    _, rep = trained
    t = rep["table"]["test"]
    assert t["pointing"] == 203 and t["non_pointing"] == 463
    assert t["accuracy"] >= MIN_TEST_ACCURACY
    assert t["pointing_accuracy"] >= MIN_TEST_POINTING
    assert t["abstained"] < 0.12
    shapes = rep["shapes"]
    assert set(SHAPES) <= set(shapes)
    for name in ("gun", "call", "OK", "middle finger", "L", "thumbs up"):  # the shapes it holds best
        assert shapes[name]["accuracy"] >= 0.9, name
    assert np.mean([r["accuracy"] for r in shapes.values() if "accuracy" in r]) > 0.8


@pytest.mark.slow
def test_shipped_model_is_what_the_recipe_trains(trained, keypoints):
    """``deixis train-gesture --model landmarks`` (same function, same defaults) reproduces it."""
    model_json, _ = trained
    lm, _ = keypoints
    shipped = LandmarkGestureClassifier()
    assert shipped.meta["recipe"] == model_json["recipe"]
    assert shipped.band == (0.3, 0.7)
    from deixis.perception.gesture import Ensemble, pointing_probability

    r = model_json["recipe"]
    assert shipped.squeeze_deg == r["tta_squeeze_deg"] == 65.0
    mine = pointing_probability(Ensemble.from_json(model_json["mlps"]), lm, r["features"], r["tta_squeeze_deg"])
    assert np.allclose(shipped.predict_landmarks(lm), mine, atol=1e-3)


@pytest.mark.slow
def test_readme_figures_are_current(trained):
    """The README's gesture table (printed by bench_gesture.py) matches a fresh training."""
    _, rep = trained
    text = (ROOT / "README.md").read_text()
    t = rep["table"]
    for split in ("train", "validation", "test"):
        m = re.search(rf"^\| {split} \| (\d+) \| ([\d.]+)% \| (\d+) \| ([\d.]+)% \| (\d+) \| ([\d.]+)% \|",
                      text, re.MULTILINE)
        assert m, f"README has no gesture table row for {split}"
        got = [float(x) for x in m.groups()]
        want = [t[split]["pointing"], 100 * t[split]["pointing_accuracy"], t[split]["non_pointing"],
                100 * t[split]["non_pointing_accuracy"], t[split]["total"], 100 * t[split]["accuracy"]]
        assert got[0::2] == want[0::2]
        assert np.allclose(got[1::2], want[1::2], atol=1.5), (split, got, want)
    for name, r in rep["shapes"].items():
        if "accuracy" not in r:
            continue
        m = re.search(rf"^\| {re.escape(name)} \| [a-z ]+ \| \d+ \| ([\d.]+)% \|", text, re.MULTILINE)
        assert m, f"README has no row for the shape {name}"
        assert abs(float(m.group(1)) - 100 * r["accuracy"]) <= 3.0, name


def test_training_is_reproducible(csv_path):
    a, ra = train_landmark_classifier(csv_path, seed=4, members=1, epochs=8, per_shape=20, test_per_shape=20)
    b, rb = train_landmark_classifier(csv_path, seed=4, members=1, epochs=8, per_shape=20, test_per_shape=20)
    assert a["mlps"] == b["mlps"] and ra["table"] == rb["table"]
    c, _ = train_landmark_classifier(csv_path, seed=5, members=1, epochs=8, per_shape=20, test_per_shape=20)
    assert c["mlps"] != a["mlps"]
    with pytest.raises(InputError, match="unknown training settings \\['depth'\\]"):
        train_landmark_classifier(csv_path, depth=3)


def test_score_is_the_probability_of_pointing_and_unclear_abstains(tmp_path, keypoints):
    from importlib.resources import files

    lm, labels = keypoints
    path = tmp_path / "m.json"
    path.write_text(files("deixis").joinpath("data", "gesture_landmarks.json").read_text())
    clf = LandmarkGestureClassifier(path)
    p = clf.predict_landmarks(lm[labels == 2][-50:])
    for row, pr in zip(lm[labels == 2][-50:], p, strict=True):
        res = clf(None, HandDetection(Box(0, 0, 10, 10), 1.0, landmarks_px=row))
        assert res.score == pytest.approx(pr)
        assert res.label == label_of(pr, (0.3, 0.7))
    assert label_of(0.8, (0.3, 0.7)) == "pointing" and label_of(0.3, (0.3, 0.7)) == "not_pointing"
    assert label_of(0.5, (0.3, 0.7)) == "unclear"
    assert GestureResult("pointing", 0.971).display == "pointing 0.97"
    assert GestureResult("not_pointing", 0.03).display == "not pointing 0.03"
    half = LandmarkGestureClassifier(path, threshold=0.5)
    assert half.band == (0.5, 0.5) and half(None, HandDetection(Box(0, 0, 1, 1), 1.0, landmarks_px=lm[0])).label != "unclear"
    with pytest.raises(InputError, match="abstain band must satisfy"):
        LandmarkGestureClassifier(path, abstain=(0.8, 0.2))


def test_bad_inputs(tmp_path):
    with pytest.raises(InputError, match=r"shape \(21, 2\)"):
        hand_features(np.zeros((20, 2)))
    with pytest.raises(InputError, match="must be finite"):
        hand_features(np.full((21, 2), np.nan))
    with pytest.raises(InputError, match="needs hand landmarks"):
        LandmarkGestureClassifier()(None, HandDetection(Box(0, 0, 5, 5), 1.0))
    with pytest.raises(InputError, match="unknown gesture classifier 'svm'"):
        get_gesture_classifier("svm")
    bad = tmp_path / "k.csv"
    bad.write_text("1,2,3\n")
    with pytest.raises(InputError, match="line 1: expected 43 values"):
        load_keypoint_csv(bad)
    with pytest.raises(InputError, match="test_start must be in"):
        block_split(np.zeros(10, int), test_start=0.9)
    junk = tmp_path / "m.json"
    junk.write_text(json.dumps({"mlps": []}))
    with pytest.raises(InputError, match="non-empty list"):
        LandmarkGestureClassifier(junk)
    custom = get_gesture_classifier(lambda img, hand: None)
    assert callable(custom)
