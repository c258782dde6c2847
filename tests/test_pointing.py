"""End to end from a raw RGB-D frame: detect, classify, segment, estimate (real colour)."""

import numpy as np
import pytest

from tests.hybrid import hybrid_frame

pytest.importorskip("mediapipe")


@pytest.fixture(scope="module")
def detector():
    from deixis.perception import get_detector

    det = get_detector("mediapipe", static_image_mode=True)
    yield det
    det.close()


# frames 12-45 show the index finger extended (later ones a little finger, not in the
# classifier's training data)
@pytest.mark.parametrize("index", [14, 19, 30, 40])
def test_pointing_hand_found_and_estimated(sample_data, detector, index):
    from deixis.pointing import find_pointing_hands

    frame, truth = hybrid_frame(sample_data / "tfjs-hands-pose", index)
    rep = find_pointing_hands(frame, detector)
    assert len(rep.hands) == 1
    h = rep.hands[0]
    assert h.gesture.label == "pointing" and h.gesture.score > 0.5
    est = h.direction.estimate
    assert est.ok, est.reason
    err = np.degrees(np.arccos(np.clip(est.direction @ truth, -1, 1)))
    assert err < 25.0
    assert est.sign_source == "arm"  # the wrist landmark, lifted with depth
    assert set(rep.timing_ms) >= {"detect", "classify", "direction", "total"}


def test_cli_estimate_without_box(sample_data, tmp_path, capsys):
    import json

    import cv2

    from deixis.cli import main
    from deixis.io.cameras import save_camera

    frame, _ = hybrid_frame(sample_data / "tfjs-hands-pose", 19)
    cv2.imwrite(str(tmp_path / "c.png"), cv2.cvtColor(frame.color, cv2.COLOR_RGB2BGR))
    cv2.imwrite(str(tmp_path / "d.png"), np.round(frame.depth * 1000).astype(np.uint16))
    save_camera(frame.camera, tmp_path / "cam.json")
    rc = main(["estimate", "--color", str(tmp_path / "c.png"), "--depth", str(tmp_path / "d.png"),
               "--camera", str(tmp_path / "cam.json"), "--json", "--overlay", str(tmp_path / "o.png")])
    assert rc == 0
    out = json.loads(capsys.readouterr().out)
    hand = out["hands"][0]
    for k in ("box", "handedness", "gesture", "gesture_score", "landmarks_px", "estimate"):
        assert k in hand
    assert hand["estimate"]["status"] == "ok"
    assert (tmp_path / "o.png").stat().st_size > 1000


def test_cli_detect_json(sample_data, capsys, tmp_path):
    import json

    from deixis.cli import main

    blank = tmp_path / "blank.png"
    import cv2

    cv2.imwrite(str(blank), np.full((240, 320, 3), 128, np.uint8))
    rc = main(["detect", str(sample_data / "tfjs-hands-pose" / "hands.jpg"), str(blank), "--json",
               "--overlay", str(tmp_path / "ov")])
    assert rc == 0
    lines = [json.loads(x) for x in capsys.readouterr().out.strip().splitlines()]
    assert len(lines) == 2
    a, b = lines
    assert set(a) >= {"image", "hands", "people"} and len(a["hands"]) == 2
    for h in a["hands"]:
        assert set(h) >= {"box", "handedness", "gesture", "gesture_score", "landmarks_px"}
        assert h["gesture"] == "not_pointing" and len(h["landmarks_px"]) == 21
    assert b["hands"] == [] and b["people"] == []
    assert (tmp_path / "ov" / "hands_overlay.png").exists()
