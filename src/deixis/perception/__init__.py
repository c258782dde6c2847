"""Perception: hand and person detectors, gesture classifiers, hand-person association.

Detectors share one protocol: ``detect(rgb (H, W, 3) uint8) -> Detections`` and ``close()``.
Backends (each in its own adapter module): ``mediapipe`` (the embedded default), ``onnx``
(user YOLO-style models), ``darknet`` (the seed's YOLOv4 files through OpenCV DNN).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, Protocol

import numpy as np

from deixis.errors import InputError
from deixis.perception.association import associate
from deixis.perception.classifiers import get_gesture_classifier
from deixis.perception.gesture import GestureResult
from deixis.perception.keypoints import BODY_KEYPOINTS, HAND_LANDMARKS
from deixis.perception.types import Detections, HandDetection, PersonDetection

__all__ = [
    "BODY_KEYPOINTS",
    "DETECTORS",
    "Detector",
    "Detections",
    "GestureResult",
    "HAND_LANDMARKS",
    "HandDetection",
    "PersonDetection",
    "associate",
    "get_detector",
    "get_gesture_classifier",
]


class Detector(Protocol):
    """What every detector backend offers."""

    name: str

    def detect(self, rgb: np.ndarray) -> Detections: ...

    def close(self) -> None: ...


def _mediapipe(**kw: Any) -> Detector:
    from deixis.perception.mediapipe_backend import MediaPipeDetector

    return MediaPipeDetector(**kw)


def _onnx(model: str | None = None, config: Any = None, **kw: Any) -> Detector:
    from deixis.perception.yolo import YoloOnnxDetector

    if model is None:
        raise InputError("the onnx detector needs model=PATH (a YOLO-style .onnx file)")
    return YoloOnnxDetector(model, config, **kw)


def _darknet(cfg: str | None = None, weights: str | None = None, config: Any = None) -> Detector:
    from deixis.perception.yolo import DarknetDetector

    if cfg is None or weights is None:
        raise InputError("the darknet detector needs cfg=PATH and weights=PATH")
    return DarknetDetector(cfg, weights, config)


DETECTORS: dict[str, Callable[..., Detector]] = {"mediapipe": _mediapipe, "onnx": _onnx, "darknet": _darknet}


def get_detector(name: str | Detector = "mediapipe", **kwargs: Any) -> Detector:
    """A detector by name (``mediapipe``, ``onnx``, ``darknet``) or an object as given."""
    if not isinstance(name, str):
        return name
    try:
        factory = DETECTORS[name]
    except KeyError:
        raise InputError(f"unknown detector {name!r}; expected one of {sorted(DETECTORS)}") from None
    return factory(**kwargs)
