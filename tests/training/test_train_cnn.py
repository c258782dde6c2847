"""Training the seed's gesture CNN end to end on real crops (video + reference keypoints) and
synthetic crops, then running it with onnxruntime."""

import numpy as np
import pytest

pytest.importorskip("torch")
pytest.importorskip("onnxruntime")


@pytest.mark.slow
def test_train_export_and_infer(sample_data, tmp_path, capsys):
    from deixis.cli import main
    from deixis.io.isl import read_gesture_set
    from deixis.perception.gesture_cnn import CnnGestureClassifier
    from deixis.training.crops import write_gesture_set

    tf = sample_data / "tfjs-hands-pose"
    counts = write_gesture_set(tmp_path / "set", video=tf / "asl_hand.25fps.mp4",
                               video_keypoints=tf / "asl_hand.full.json", video_stride=3,
                               synthetic=40, seed=2)
    assert counts["train"]["pointing"] > 10 and counts["train"]["non_pointing"] > 10
    rc = main(["train-gesture", str(tmp_path / "set"), "--epochs", "6", "--patience", "3",
               "--out", str(tmp_path / "g.onnx")])
    out = capsys.readouterr().out
    assert rc == 0 and "validation accuracy" in out and "wrote" in out
    clf = CnnGestureClassifier(tmp_path / "g.onnx")
    crops = read_gesture_set(tmp_path / "set")
    from deixis.io.images import read_color

    test = [c for c in crops if c.split == "test"]
    p = clf.predict_crops([read_color(c.path) for c in test])
    acc = float(((p >= 0.5).astype(int) == np.array([c.label for c in test])).mean())
    assert acc > 0.75


def test_cnn_classifier_rejects_bad_models(tmp_path):
    from deixis.errors import InputError
    from deixis.perception.gesture_cnn import CnnGestureClassifier

    with pytest.raises(InputError, match="does not exist"):
        CnnGestureClassifier(tmp_path / "none.onnx")
    bad = tmp_path / "x.onnx"
    bad.write_bytes(b"\x00\x01")
    with pytest.raises(InputError, match="not a loadable ONNX model"):
        CnnGestureClassifier(bad)
