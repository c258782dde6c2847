"""The embedded MediaPipe detector on real photos and video, against the reference keypoints."""

import numpy as np
import pytest

from deixis.errors import InputError
from deixis.perception.keypoints import BODY_KEYPOINTS
from tests.perception.conftest import video_frames

pytest.importorskip("mediapipe")


def test_two_hands_on_real_photo(static_detector, hands_img, expected):
    found = static_detector.detect(hands_img)
    assert len(found.hands) == 2
    ref = np.asarray(expected["hands.jpg"]["keypoints_px_21x2_per_hand"], float)
    for h in found.hands:
        err = min(np.linalg.norm(h.landmarks_px - r, axis=1).mean() for r in ref)
        assert err < 12.0  # the tfjs tests' tolerance is 12 px per keypoint
        assert h.handedness in ("left", "right") and h.score > 0.8
        assert h.box.contains(*h.landmarks_px[8])


def test_pose_on_real_photo(static_detector, pose_img, expected):
    found = static_detector.detect(pose_img)
    assert len(found.people) == 1
    p = found.people[0]
    ref = np.asarray(expected["pose.jpg"]["landmarks_px_33x2"], float)
    got = np.array([p.keypoints_px[n] for n in BODY_KEYPOINTS])
    err = np.linalg.norm(got - ref, axis=1)
    assert err.mean() < 8.0 and np.median(err) < 6.0
    # anatomical sides: the person faces the camera, so the left shoulder is on the image right
    assert p.keypoints_px["left_shoulder"][0] > p.keypoints_px["right_shoulder"][0]
    assert p.mask is not None and p.mask.shape == pose_img.shape[:2] and 0.05 < p.mask.mean() < 0.8


def test_video_mode_tracks_the_reference(tfjs, asl_refs):
    from deixis.perception.mediapipe_backend import MediaPipeDetector

    idx = list(range(0, 60, 3))
    frames = video_frames(tfjs / "asl_hand.25fps.mp4", range(60))
    errs = []
    with MediaPipeDetector(static_image_mode=False, pose=False) as det:
        for i in range(60):
            found = det.detect(frames[i])
            if i in idx:
                assert found.hands, f"no hand in frame {i}"
                errs.append(np.linalg.norm(found.hands[0].landmarks_px - asl_refs[i, :, :2], axis=1).mean())
    assert np.median(errs) < 22.0  # tfjs accepts 22 px on this video


def test_handedness_follows_mirroring(hands_img):
    from deixis.perception.mediapipe_backend import MediaPipeDetector

    with MediaPipeDetector(static_image_mode=True, pose=False) as a, \
         MediaPipeDetector(static_image_mode=True, pose=False, mirrored=True) as b:
        ha = sorted((h.box.x0, h.handedness) for h in a.detect(hands_img).hands)
        hb = sorted((h.box.x0, h.handedness) for h in b.detect(hands_img).hands)
    swap = {"left": "right", "right": "left"}
    assert [swap[x[1]] for x in ha] == [x[1] for x in hb]


def test_empty_image_gives_empty_lists(static_detector):
    found = static_detector.detect(np.full((480, 640, 3), 200, np.uint8))
    assert found.hands == () and found.people == ()
    assert found.timing_ms["total"] > 0


@pytest.mark.parametrize("complexity", [0, 2])
def test_pose_complexity_refused(complexity):
    from deixis.perception.mediapipe_backend import MediaPipeDetector

    with pytest.raises(InputError, match="pose_model_complexity must be 1"):
        MediaPipeDetector(pose_model_complexity=complexity)


def test_bad_image_type(static_detector):
    from deixis.errors import InputTypeError

    with pytest.raises(InputTypeError, match="uint8"):
        static_detector.detect(np.zeros((10, 10, 3), np.float32))
    with pytest.raises(InputError, match=r"\(H, W, 3\)"):
        static_detector.detect(np.zeros((10, 10), np.uint8))


def _closeups(tfjs, asl_refs, indices):
    """Crops of real video frames cut to the reference hand box: the hand touches every border."""
    frames = video_frames(tfjs / "asl_hand.25fps.mp4", indices)
    out = []
    for i in indices:
        r = asl_refs[i, :, :2]
        (x0, y0), (x1, y1) = r.min(axis=0).astype(int), r.max(axis=0).astype(int)
        out.append((frames[i][max(y0, 0) : y1, max(x0, 0) : x1].copy(), r - [max(x0, 0), max(y0, 0)]))
    return out


def test_second_pass_finds_close_up_hands(tfjs, asl_refs):
    from deixis.perception.mediapipe_backend import MediaPipeDetector

    crops = _closeups(tfjs, asl_refs, list(range(10, 325, 20)))
    found = {}
    for second in (False, True):
        n = 0
        with MediaPipeDetector(static_image_mode=True, pose=False, second_pass=second) as det:
            for img, ref in crops:
                hands = det.detect(img).hands
                n += any(np.linalg.norm(h.landmarks_px - ref, axis=1).mean() < 30 for h in hands)
        found[second] = n
    assert found[True] >= 8 and found[True] >= found[False] + 6, found


def test_second_pass_settings_checked():
    from deixis.perception.mediapipe_backend import MediaPipeDetector

    with pytest.raises(InputError, match="second_pass_confidence must be in"):
        MediaPipeDetector(second_pass_confidence=0.0)


def test_full_palm_detector_with_the_lite_landmark_model(hands_img, expected):
    """hand_landmark_complexity=0 keeps the full palm detector (the same hands found) and runs
    the lite landmark model: landmarks still within the tfjs tolerance of the reference."""
    from deixis.perception.mediapipe_backend import MediaPipeDetector

    ref = np.asarray(expected["hands.jpg"]["keypoints_px_21x2_per_hand"], float)
    with MediaPipeDetector(static_image_mode=True, pose=False, second_pass=False, hand_landmark_complexity=0) as det:
        found = det.detect(hands_img)
    assert len(found.hands) == 2
    for h in found.hands:
        assert min(np.linalg.norm(h.landmarks_px - r, axis=1).mean() for r in ref) < 12.0
        assert h.handedness in ("left", "right") and h.landmarks_world is not None
    with pytest.raises(InputError, match="hand_landmark_complexity must be 0 or 1"):
        MediaPipeDetector(hand_landmark_complexity=2)
