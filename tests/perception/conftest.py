import json
import warnings

import numpy as np
import pytest

from deixis.io.images import read_color


@pytest.fixture(scope="session")
def tfjs(sample_data_session):
    return sample_data_session / "tfjs-hands-pose"


@pytest.fixture(scope="session")
def sample_data_session():
    from tests.conftest import sample_data_dir

    d = sample_data_dir()
    if not d.is_dir():
        pytest.skip(f"real sample data not found at {d} (set DEIXIS_SAMPLE_DATA)")
    return d


@pytest.fixture(scope="session")
def expected(tfjs):
    return json.loads((tfjs / "expected_keypoints.json").read_text())


@pytest.fixture(scope="session")
def static_detector():
    pytest.importorskip("mediapipe")
    from deixis.perception.mediapipe_backend import MediaPipeDetector

    warnings.filterwarnings("ignore", message=r"SymbolDatabase\.GetPrototype")
    det = MediaPipeDetector(static_image_mode=True, segmentation=True)
    yield det
    det.close()


@pytest.fixture(scope="session")
def hands_img(tfjs):
    return read_color(tfjs / "hands.jpg")


@pytest.fixture(scope="session")
def pose_img(tfjs):
    return read_color(tfjs / "pose.jpg")


def video_frames(path, indices):
    import cv2

    cap = cv2.VideoCapture(str(path))
    out = {}
    i = 0
    want = set(indices)
    while want:
        ok, bgr = cap.read()
        if not ok:
            break
        if i in want:
            out[i] = cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)
            want.discard(i)
        i += 1
    cap.release()
    return out


@pytest.fixture(scope="session")
def asl_refs(tfjs):
    return np.asarray(json.loads((tfjs / "asl_hand.full.json").read_text()))
