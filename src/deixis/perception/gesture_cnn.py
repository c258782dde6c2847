"""The seed's pointing-gesture CNN (Fig. 3), run with onnxruntime.

The seed's public implementation feeds 64 x 64 grayscale hand crops scaled to 0..1 and reads
class 1 as *pointing*. :class:`CnnGestureClassifier` does the same with any ONNX model of input
(N, 1, 64, 64) and output (N, 2) (logits or probabilities); ``deixis train-gesture`` trains one
(:mod:`deixis.training.cnn`, PyTorch) and exports it. Inference needs onnxruntime only.

Example:
    >>> clf = CnnGestureClassifier("gesture.onnx")  # doctest: +SKIP
    >>> clf.predict_crops([crop_rgb]).round(2)  # doctest: +SKIP
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import cv2
import numpy as np

from deixis.errors import InputError
from deixis.perception.gesture import GestureResult, label_of
from deixis.perception.onnx_session import onnx_session
from deixis.perception.types import HandDetection

__all__ = ["CROP_SIZE", "CnnGestureClassifier", "crop_hand", "preprocess_crops"]

CROP_SIZE = 64


def crop_hand(image: np.ndarray, box: object, margin: float = 0.0) -> np.ndarray:
    """The (h, w, 3) RGB crop of a hand box (clipped to the image; at least 1 x 1)."""
    from deixis.frame import Box

    b = box if isinstance(box, Box) else Box.from_xyxy(box)
    if margin:
        b = b.expand(margin)
    h, w = image.shape[:2]
    b = b.clip(w, h)
    if b.area == 0:
        raise InputError(f"hand box {list(b.xyxy)} is empty inside the {w}x{h} image")
    return image[b.y0 : b.y1, b.x0 : b.x1]


def preprocess_crops(crops: Sequence[np.ndarray], size: int = CROP_SIZE) -> np.ndarray:
    """RGB (or gray) crops to the network input: (N, 1, size, size) float32 in 0..1."""
    out = np.empty((len(crops), 1, size, size), np.float32)
    for i, c in enumerate(crops):
        c = np.asarray(c)
        if c.ndim == 3:
            c = cv2.cvtColor(c, cv2.COLOR_RGB2GRAY)
        if c.dtype != np.uint8 or c.ndim != 2 or c.size == 0:
            raise InputError(f"crop {i} must be a non-empty uint8 RGB or gray image, got {c.dtype} {c.shape}")
        out[i, 0] = cv2.resize(c, (size, size), interpolation=cv2.INTER_AREA) / 255.0
    return out


class CnnGestureClassifier:
    """Pointing / not pointing from the hand crop with an ONNX CNN.

    Args:
        model_path: the ONNX file (from ``deixis train-gesture``, or your own of the same
            input and output layout).
        threshold: probability of pointing above which the hand is pointing.
    """

    name = "cnn"

    def __init__(self, model_path: str | Path, threshold: float = 0.5) -> None:
        p = Path(model_path)
        self.session, self.input_name, shape = onnx_session(p, "gesture model")
        if len(shape) != 4 or shape[1] not in (1, "1") or any(
            isinstance(s, int) and s != CROP_SIZE for s in shape[2:]
        ):
            raise InputError(f"gesture model {p}: expected input (N, 1, {CROP_SIZE}, {CROP_SIZE}), got {shape}")
        self.threshold = float(threshold)

    def predict_crops(self, crops: Sequence[np.ndarray]) -> np.ndarray:
        """Probability of pointing for each crop: (N,)."""
        if len(crops) == 0:
            return np.zeros(0)
        out = self.session.run(None, {self.input_name: preprocess_crops(crops)})[0]
        out = np.asarray(out, dtype=np.float64)
        if out.ndim != 2 or out.shape[1] != 2:
            raise InputError(f"gesture model: expected an (N, 2) output, got {out.shape}")
        if np.all(out >= 0) and np.allclose(out.sum(axis=1), 1.0, atol=1e-3):
            return out[:, 1]
        e = np.exp(out - out.max(axis=1, keepdims=True))
        return np.asarray(e[:, 1] / e.sum(axis=1))

    def __call__(self, image: np.ndarray | None, hand: HandDetection) -> GestureResult:
        if image is None:
            raise InputError("the CNN gesture classifier needs the colour image")
        p = float(self.predict_crops([crop_hand(image, hand.box)])[0])
        return GestureResult(label_of(p, (self.threshold, self.threshold)), p)
