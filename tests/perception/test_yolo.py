"""ONNX YOLO decoding with real onnxruntime on graphs built here (no mock)."""

import numpy as np
import pytest

from deixis.errors import InputError
from deixis.perception.yolo import YoloOnnxDetector, decode_yolo, letterbox, load_yolo_config, nms

onnx = pytest.importorskip("onnx")
pytest.importorskip("onnxruntime")
from onnx import TensorProto, helper  # noqa: E402


def _const_model(path, out: np.ndarray, size=(416, 416)):
    """A graph whose output is ``out`` plus 0 * mean(input): known boxes through onnxruntime."""
    w, h = size
    const = helper.make_tensor("c", TensorProto.FLOAT, out.shape, out.astype(np.float32).ravel().tolist())
    nodes = [
        helper.make_node("ReduceMean", ["images"], ["m"], keepdims=0),
        helper.make_node("Mul", ["m", "zero"], ["z"]),
        helper.make_node("Add", ["c", "z"], ["output"]),
    ]
    graph = helper.make_graph(
        nodes, "yolo_const",
        [helper.make_tensor_value_info("images", TensorProto.FLOAT, [1, 3, h, w])],
        [helper.make_tensor_value_info("output", TensorProto.FLOAT, list(out.shape))],
        initializer=[const, helper.make_tensor("zero", TensorProto.FLOAT, [], [0.0])],
    )
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", 13)])
    model.ir_version = 8
    onnx.save(model, str(path))
    return path


def _rows_v5():
    # cx, cy, w, h, obj, hand, person  (model-input pixels, 416 x 416)
    return np.array([[[208, 208, 40, 40, 0.9, 0.95, 0.05],
                      [210, 209, 42, 40, 0.8, 0.90, 0.10],     # duplicate of the first: NMS drops it
                      [100, 300, 120, 200, 0.9, 0.05, 0.9],
                      [50, 50, 10, 10, 0.1, 0.5, 0.5]]])      # below the threshold


def test_yolov5_layout_through_onnxruntime(tmp_path):
    model = _const_model(tmp_path / "m.onnx", _rows_v5())
    det = YoloOnnxDetector(model, {"classes": ["hand", "person"], "input_size": [416, 416]})
    # a 832 x 416 image: scale 0.5, pad 104 px top and bottom in the model input
    found = det.detect(np.zeros((416, 832, 3), np.uint8))
    assert len(found.hands) == 1 and len(found.people) == 1
    hb = found.hands[0].box
    assert hb.xyxy == pytest.approx((376, 168, 456, 248), abs=1)
    pb = found.people[0].box
    assert pb.xyxy == pytest.approx((80, 192, 320, 416), abs=1)
    assert found.hands[0].score == pytest.approx(0.9 * 0.95, rel=1e-5)


def test_yolov8_and_end2end_layouts():
    v8 = np.array([[[208.0, 100.0], [208.0, 100.0], [40.0, 20.0], [40.0, 20.0], [0.9, 0.1], [0.1, 0.8]]])
    b, s, c = decode_yolo(v8, 2)
    assert c.tolist() == [0, 1] and b[0].tolist() == [188, 188, 228, 228]
    e2e = np.array([[[10, 20, 30, 40, 0.7, 1], [0, 0, 5, 5, 0.1, 0]]])
    b, s, c = decode_yolo(e2e, 2)
    assert b.tolist() == [[10, 20, 30, 40]] and c.tolist() == [1]


def test_unknown_layout_message():
    with pytest.raises(InputError, match="fits no layout for 2 classes"):
        decode_yolo(np.zeros((1, 10, 9)), 2)


def test_letterbox_and_nms():
    img, s, pad = letterbox(np.zeros((100, 200, 3), np.uint8), (416, 416))
    assert img.shape == (416, 416, 3) and s == pytest.approx(2.08) and pad == (0.0, 104.0)
    keep = nms(np.array([[0, 0, 10, 10], [1, 1, 11, 11], [20, 20, 30, 30]]), np.array([0.9, 0.8, 0.7]), 0.5)
    assert keep.tolist() == [0, 2]


def test_wrong_input_shape_and_bad_files(tmp_path):
    model = _const_model(tmp_path / "m.onnx", _rows_v5(), size=(320, 320))
    with pytest.raises(InputError, match="does not match"):
        YoloOnnxDetector(model, {"input_size": [416, 416]})
    with pytest.raises(InputError, match="does not exist"):
        YoloOnnxDetector(tmp_path / "missing.onnx")
    bad = tmp_path / "bad.onnx"
    bad.write_bytes(b"not a model")
    with pytest.raises(InputError, match="not a loadable ONNX model"):
        YoloOnnxDetector(bad)
    with pytest.raises(InputError, match=r"unknown key\(s\) \['anchors'\]"):
        load_yolo_config({"anchors": []})
    with pytest.raises(InputError, match="hand_class 'hand' is not among"):
        load_yolo_config({"classes": ["face", "person"]})


def test_darknet_loader_available():
    import cv2

    assert hasattr(cv2.dnn, "readNetFromDarknet")  # OpenCV 4.13 keeps it (pinned for this)


def _tiny_darknet(tmp_path, hand_bias=6.0):
    """A real Darknet model: one 1x1 convolution and a YOLO layer (2 classes, 3 anchors)."""
    import struct

    cfg = tmp_path / "tiny.cfg"
    cfg.write_text("[net]\nwidth=64\nheight=64\nchannels=3\n\n[convolutional]\nsize=1\nstride=1\n"
                   "pad=0\nfilters=21\nactivation=linear\n\n[yolo]\nmask=0,1,2\n"
                   "anchors=10,14, 23,27, 37,58\nclasses=2\nnum=3\n")
    bias = np.zeros(21, np.float32)
    for a in range(3):
        bias[a * 7 + 4] = 6.0  # objectness
        bias[a * 7 + 5] = hand_bias  # class 0: hand
        bias[a * 7 + 6] = -6.0
    weights = tmp_path / "tiny.weights"
    with weights.open("wb") as f:
        f.write(struct.pack("<iii", 0, 2, 0))
        f.write(struct.pack("<q", 0))
        bias.tofile(f)
        np.zeros(21 * 3, np.float32).tofile(f)
    return cfg, weights


def test_darknet_detector_runs_a_real_darknet_model(tmp_path):
    from deixis.perception.yolo import DarknetDetector

    cfg, weights = _tiny_darknet(tmp_path)
    det = DarknetDetector(cfg, weights, {"input_size": [64, 64], "iou_threshold": 0.3})
    found = det.detect(np.zeros((48, 64, 3), np.uint8))
    assert found.hands and not found.people
    assert all(0.9 < h.score <= 1.0 for h in found.hands)
    assert all(h.box.x1 <= 64 and h.box.y1 <= 48 for h in found.hands)
    with pytest.raises(InputError, match="does not exist"):
        DarknetDetector(tmp_path / "nope.cfg", weights)
