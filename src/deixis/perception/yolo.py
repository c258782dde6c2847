"""YOLO-style detectors supplied by the user: ONNX models (onnxruntime) and Darknet files
(OpenCV DNN), with letterbox pre-processing, output decoding and non-maximum suppression.

Output layouts decoded (``layout="auto"`` tells them apart by shape):

- ``"yolov5"``: (1, N, 5 + C) rows ``cx, cy, w, h, objectness, class scores...`` (YOLOv5/v7,
  YOLOX-style exports), in input pixels;
- ``"yolov8"``: (1, 4 + C, N) columns ``cx, cy, w, h, class scores...`` (YOLOv8/v11 exports);
- ``"end2end"``: (1, N, 6) or (N, 6) rows ``x0, y0, x1, y1, score, class`` (exports with NMS
  inside, YOLOv10);
- Darknet (YOLOv4, the seed's detector at 416 x 416): OpenCV's per-scale (N, 5 + C) outputs with
  coordinates as fractions of the input.

A small config (JSON or YAML) names the classes and the input: ``{"classes": ["hand",
"person"], "input_size": [416, 416], "layout": "auto", "scale": 255, "rgb": true,
"hand_class": "hand", "person_class": "person"}``; missing keys take these defaults.

Example:
    >>> det = YoloOnnxDetector("hands_people.onnx", config="hands_people.yaml")  # doctest: +SKIP
    >>> found = det.detect(rgb)  # doctest: +SKIP
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from deixis.errors import InputError
from deixis.frame import Box, check_color
from deixis.io.structured import load_structured
from deixis.perception.onnx_session import onnx_session
from deixis.perception.types import Detections, HandDetection, PersonDetection

__all__ = ["DarknetDetector", "YoloConfig", "YoloOnnxDetector", "decode_yolo", "letterbox", "nms", "load_yolo_config"]

LAYOUTS = ("auto", "yolov5", "yolov8", "end2end")


@dataclass(frozen=True)
class YoloConfig:
    """How to run and read a YOLO model (see the module docstring)."""

    classes: tuple[str, ...] = ("hand", "person")
    input_size: tuple[int, int] = (416, 416)  # width, height
    layout: str = "auto"
    scale: float = 255.0
    rgb: bool = True
    hand_class: str = "hand"
    person_class: str = "person"
    conf_threshold: float = 0.25
    iou_threshold: float = 0.45
    extra: dict[str, Any] = field(default_factory=dict)


def load_yolo_config(config: str | Path | dict[str, Any] | YoloConfig | None) -> YoloConfig:
    """A :class:`YoloConfig` from a file (JSON/YAML), a mapping or as given."""
    if config is None:
        return YoloConfig()
    if isinstance(config, YoloConfig):
        return config
    where = "YOLO config"
    if isinstance(config, str | Path):
        p = Path(config)
        where = f"YOLO config {p}"
        data = load_structured(p, "YOLO config")
    else:
        data = dict(config)
    if not isinstance(data, dict):
        raise InputError(f"{where}: expected a mapping of keys")
    known = set(YoloConfig.__dataclass_fields__) - {"extra"}
    unknown = sorted(set(data) - known)
    if unknown:
        raise InputError(f"{where}: unknown key(s) {unknown}; expected {sorted(known)}")
    kw: dict[str, Any] = dict(data)
    if "classes" in kw:
        if not isinstance(kw["classes"], list | tuple) or not all(isinstance(c, str) for c in kw["classes"]):
            raise InputError(f"{where}: classes must be a list of names")
        kw["classes"] = tuple(kw["classes"])
    if "input_size" in kw:
        size = kw["input_size"]
        if (not isinstance(size, list | tuple) or len(size) != 2
                or not all(isinstance(s, int) and 32 <= s <= 4096 for s in size)):
            raise InputError(f"{where}: input_size must be [width, height] in 32..4096, got {size!r}")
        kw["input_size"] = (int(size[0]), int(size[1]))
    if kw.get("layout", "auto") not in LAYOUTS:
        raise InputError(f"{where}: layout must be one of {LAYOUTS}, got {kw['layout']!r}")
    cfg = YoloConfig(**kw)
    for key in ("hand_class", "person_class"):
        if getattr(cfg, key) not in cfg.classes:
            raise InputError(f"{where}: {key} {getattr(cfg, key)!r} is not among classes {list(cfg.classes)}")
    return cfg


def letterbox(rgb: np.ndarray, size: tuple[int, int]) -> tuple[np.ndarray, float, tuple[float, float]]:
    """Resize keeping the aspect ratio and pad to ``size`` (w, h) with grey (114).

    Returns:
        (padded image, scale, (pad_x, pad_y)); an input pixel p maps to ``p * scale + pad``.
    """
    h, w = rgb.shape[:2]
    tw, th = size
    s = min(tw / w, th / h)
    nw, nh = int(round(w * s)), int(round(h * s))
    px, py = (tw - nw) / 2.0, (th - nh) / 2.0
    out = np.full((th, tw, 3), 114, np.uint8)
    x0, y0 = int(round(px - 0.1)), int(round(py - 0.1))
    out[y0 : y0 + nh, x0 : x0 + nw] = cv2.resize(rgb, (nw, nh), interpolation=cv2.INTER_LINEAR)
    return out, s, (float(x0), float(y0))


def nms(boxes_xyxy: np.ndarray, scores: np.ndarray, iou_threshold: float,
        class_ids: np.ndarray | None = None) -> np.ndarray:
    """Indices kept by non-maximum suppression (per class when ``class_ids`` is given), best
    first: OpenCV's ``cv2.dnn.NMSBoxesBatched``."""
    b = np.asarray(boxes_xyxy, np.float64).reshape(-1, 4)
    sc = np.asarray(scores, np.float64).reshape(-1)
    if b.shape[0] == 0:
        return np.zeros(0, np.int64)
    xywh = np.stack([b[:, 0], b[:, 1], np.maximum(b[:, 2] - b[:, 0], 0), np.maximum(b[:, 3] - b[:, 1], 0)], axis=1)
    cls = np.zeros(len(b), np.int32) if class_ids is None else np.asarray(class_ids, np.int32).reshape(-1)
    kept = cv2.dnn.NMSBoxesBatched(xywh.tolist(), sc.tolist(), cls.tolist(), -1.0, float(iou_threshold))
    keep = np.asarray(kept, np.int64).reshape(-1)
    return keep[np.argsort(-sc[keep], kind="stable")]


def decode_yolo(output: np.ndarray, n_classes: int, layout: str = "auto",
                conf_threshold: float = 0.25) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Boxes (x0, y0, x1, y1 in model-input pixels), scores and class ids from a raw output.

    Raises:
        InputError: an output whose shape fits no known layout (the message shows it).
    """
    out = np.asarray(output, dtype=np.float64)
    if out.ndim == 3 and out.shape[0] == 1:
        out = out[0]
    if out.ndim != 2:
        raise InputError(f"YOLO output must be (1, N, K) or (N, K), got {np.shape(output)}")
    if layout == "auto":
        if out.shape[1] == 6 and n_classes != 1:
            layout = "end2end"
        elif out.shape[1] == 5 + n_classes:
            layout = "yolov5"
        elif out.shape[0] == 4 + n_classes:
            layout = "yolov8"
        elif out.shape[1] == 4 + n_classes:
            out, layout = out.T, "yolov8"
        else:
            raise InputError(
                f"YOLO output {np.shape(output)} fits no layout for {n_classes} classes: expected "
                f"(N, {5 + n_classes}) yolov5, ({4 + n_classes}, N) yolov8 or (N, 6) end2end"
            )
    if layout == "end2end":
        boxes, scores, cls = out[:, :4], out[:, 4], out[:, 5].astype(np.int64)
    else:
        if layout == "yolov8":
            rows = out.T if out.shape[0] == 4 + n_classes else out
            cls_scores = rows[:, 4:]
        elif layout == "yolov5":
            rows = out
            cls_scores = rows[:, 5:] * rows[:, 4:5]
        else:
            raise InputError(f"unknown YOLO layout {layout!r}; expected one of {LAYOUTS}")
        if cls_scores.shape[1] != n_classes:
            raise InputError(f"YOLO output has {cls_scores.shape[1]} class columns, config has {n_classes}")
        cls = np.argmax(cls_scores, axis=1)
        scores = cls_scores[np.arange(len(rows)), cls]
        cx, cy, w, h = rows[:, 0], rows[:, 1], rows[:, 2], rows[:, 3]
        boxes = np.stack([cx - w / 2, cy - h / 2, cx + w / 2, cy + h / 2], axis=1)
    keep = scores >= conf_threshold
    return boxes[keep], scores[keep], cls[keep]


class _YoloBase:
    cfg: YoloConfig

    def _to_detections(self, boxes: np.ndarray, scores: np.ndarray, cls: np.ndarray,
                       scale: float, pad: tuple[float, float], w: int, h: int,
                       timing: dict[str, float]) -> Detections:
        hands, people = [], []
        hand_id = self.cfg.classes.index(self.cfg.hand_class)
        person_id = self.cfg.classes.index(self.cfg.person_class)
        for c in (hand_id, person_id):
            sel = np.flatnonzero(cls == c)
            if sel.size == 0:
                continue
            keep = sel[nms(boxes[sel], scores[sel], self.cfg.iou_threshold)]
            for i in keep:
                x0, y0, x1, y1 = boxes[i]
                b = Box.from_xyxy(((x0 - pad[0]) / scale, (y0 - pad[1]) / scale,
                                   (x1 - pad[0]) / scale, (y1 - pad[1]) / scale)).clip(w, h)
                if b.area == 0:
                    continue
                if c == hand_id:
                    hands.append(HandDetection(b, float(scores[i])))
                else:
                    people.append(PersonDetection(b, float(scores[i])))
        return Detections(tuple(hands), tuple(people), timing)

    def close(self) -> None:
        """Nothing to release (kept for the detector protocol)."""


class YoloOnnxDetector(_YoloBase):
    """A YOLO-style hand and person detector in ONNX form, run with onnxruntime.

    Args:
        model_path: the ``.onnx`` file (only paths the user gives are loaded).
        config: a :class:`YoloConfig`, a mapping or a JSON/YAML file.
    """

    name = "onnx"

    def __init__(self, model_path: str | Path, config: str | Path | dict[str, Any] | YoloConfig | None = None) -> None:
        p = Path(model_path)
        self.session, self.input_name, shape = onnx_session(p, "detector model", onnx_suffix=True)
        self.cfg = load_yolo_config(config)
        w, h = self.cfg.input_size
        if len(shape) != 4 or shape[1] not in (3, "3") or any(
            isinstance(a, int) and a != b for a, b in zip(shape[2:], (h, w), strict=True)
        ):
            raise InputError(f"detector model {p}: input shape {shape} does not match "
                             f"(1, 3, {h}, {w}) from the config's input_size {list(self.cfg.input_size)}")

    def detect(self, rgb: np.ndarray) -> Detections:
        """Hands and people (boxes and scores; no keypoints) in an RGB image."""
        check_color(rgb, "image")
        t0 = time.perf_counter()
        h, w = rgb.shape[:2]
        img, scale, pad = letterbox(rgb if self.cfg.rgb else rgb[:, :, ::-1], self.cfg.input_size)
        blob = (img.transpose(2, 0, 1)[None].astype(np.float32) / np.float32(self.cfg.scale))
        out = self.session.run(None, {self.input_name: blob})[0]
        t1 = time.perf_counter()
        boxes, scores, cls = decode_yolo(out, len(self.cfg.classes), self.cfg.layout, self.cfg.conf_threshold)
        return self._to_detections(boxes, scores, cls, scale, pad, w, h,
                                   {"inference": (t1 - t0) * 1e3, "total": (time.perf_counter() - t0) * 1e3})


class DarknetDetector(_YoloBase):
    """The seed's own YOLOv4 (``.cfg`` + ``.weights``) through OpenCV DNN's Darknet loader.

    The loader exists in OpenCV 4.x (deixis pins 4.13); OpenCV 5 removed it, and then this
    raises a clear error.
    """

    name = "darknet"

    def __init__(self, cfg_path: str | Path, weights_path: str | Path,
                 config: str | Path | dict[str, Any] | YoloConfig | None = None) -> None:
        if not hasattr(cv2.dnn, "readNetFromDarknet"):
            raise InputError(f"OpenCV {cv2.__version__} has no Darknet loader (removed in OpenCV 5); "
                             f"install opencv-python-headless 4.x or convert the model to ONNX")
        for p in (Path(cfg_path), Path(weights_path)):
            if not p.is_file():
                raise InputError(f"Darknet file {p} does not exist")
        self.cfg = load_yolo_config(config)
        try:
            self.net = cv2.dnn.readNetFromDarknet(str(cfg_path), str(weights_path))
        except cv2.error as exc:
            raise InputError(f"Darknet model {cfg_path} / {weights_path} could not be loaded: {exc}") from None
        self.out_names = self.net.getUnconnectedOutLayersNames()

    def detect(self, rgb: np.ndarray) -> Detections:
        check_color(rgb, "image")
        t0 = time.perf_counter()
        h, w = rgb.shape[:2]
        img, scale, pad = letterbox(rgb, self.cfg.input_size)
        blob = cv2.dnn.blobFromImage(img, 1.0 / self.cfg.scale, self.cfg.input_size, swapRB=False, crop=False)
        self.net.setInput(blob)
        outs = self.net.forward(self.out_names)
        iw, ih = self.cfg.input_size
        rows = np.concatenate([np.asarray(o).reshape(-1, np.asarray(o).shape[-1]) for o in outs], axis=0)
        rows = rows.copy()
        rows[:, [0, 2]] *= iw  # Darknet gives fractions of the input
        rows[:, [1, 3]] *= ih
        rows[:, 4] = 1.0  # OpenCV's class columns already include the objectness
        boxes, scores, cls = decode_yolo(rows, len(self.cfg.classes), "yolov5", self.cfg.conf_threshold)
        return self._to_detections(boxes, scores, cls, scale, pad, w, h,
                                   {"total": (time.perf_counter() - t0) * 1e3})
