"""Pointing-gesture classifiers: is this hand pointing?

- ``"landmarks"`` (default): a small MLP on the 21 hand landmarks, in a hand-aligned frame
  (wrist at the origin, wrist -> middle knuckle up, scaled by that length, mirrored so the thumb
  is on the same side for left and right hands), so it does not care about the hand's in-plane
  rotation, size or handedness. Trained on real MediaPipe landmarks (``deixis train-gesture
  --model landmarks``); its parameters (a few KB) ship in the package.
- ``"cnn"``: the seed's two-class CNN on 64 x 64 grayscale crops, run from an ONNX file with
  onnxruntime (see :mod:`deixis.perception.gesture_cnn`).
- any callable ``fn(image, hand) -> probability of pointing``.

Per the seed, both the one-finger form and the flat hand (fingers extended together, thumb
flexed) count as pointing.

Example:
    >>> clf = get_gesture_classifier("landmarks")
    >>> clf.predict_landmarks(np.zeros((21, 2)))  # doctest: +SKIP
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from importlib.resources import files
from pathlib import Path
from typing import Any

import numpy as np

from deixis.errors import InputError
from deixis.io.structured import parse_structured, read_text
from deixis.perception.types import HandDetection

__all__ = [
    "GESTURE_CLASSIFIERS",
    "GestureResult",
    "LandmarkGestureClassifier",
    "MLP",
    "get_gesture_classifier",
    "hand_features",
]

WRIST, THUMB_MCP, INDEX_MCP, MIDDLE_MCP, PINKY_MCP = 0, 2, 5, 9, 17


def _normalise(lm: np.ndarray) -> np.ndarray:
    """(N, 21, 2) landmarks into the hand-aligned frame (see the module docstring)."""
    p = lm - lm[:, WRIST : WRIST + 1]
    up = p[:, MIDDLE_MCP]
    scale = np.linalg.norm(up, axis=1)
    scale = np.where(scale > 1e-9, scale, 1.0)
    u = up / scale[:, None]
    # rotate so that the wrist -> middle knuckle vector points along -y (image "up")
    cos, sin = -u[:, 1], -u[:, 0]
    x = p[..., 0] * cos[:, None] - p[..., 1] * sin[:, None]
    y = p[..., 0] * sin[:, None] + p[..., 1] * cos[:, None]
    q = np.stack([x, y], axis=-1) / scale[:, None, None]
    # mirror so the index knuckle is on the +x side of the pinky knuckle (left = right hands)
    flip = np.where(q[:, INDEX_MCP, 0] < q[:, PINKY_MCP, 0], -1.0, 1.0)
    q[..., 0] *= flip[:, None]
    return q


def hand_features(landmarks: np.ndarray) -> np.ndarray:
    """Features of (21, 2) or (N, 21, 2) landmarks (pixels or any 2D unit): (N, 42 + 5).

    The aligned coordinates, plus the five fingertip distances from the wrist.
    """
    lm = np.asarray(landmarks, dtype=np.float64)
    if lm.ndim == 2:
        lm = lm[None]
    if lm.shape[1:] != (21, 2):
        raise InputError(f"hand landmarks must have shape (21, 2) or (N, 21, 2), got {lm.shape}")
    if not np.all(np.isfinite(lm)):
        raise InputError("hand landmarks must be finite")
    q = _normalise(lm)
    tips = np.linalg.norm(q[:, [4, 8, 12, 16, 20]], axis=2)
    return np.concatenate([q.reshape(len(q), -1), tips], axis=1)


@dataclass(frozen=True, eq=False)
class MLP:
    """A two-layer perceptron with feature standardisation (numpy inference)."""

    mean: np.ndarray
    std: np.ndarray
    w1: np.ndarray
    b1: np.ndarray
    w2: np.ndarray
    b2: np.ndarray

    def logits(self, x: np.ndarray) -> np.ndarray:
        z = (x - self.mean) / self.std
        h = np.maximum(z @ self.w1 + self.b1, 0.0)
        return h @ self.w2 + self.b2

    def proba(self, x: np.ndarray) -> np.ndarray:
        """(N, 2) class probabilities: column 1 is *pointing*."""
        lg = self.logits(x)
        lg = lg - lg.max(axis=1, keepdims=True)
        e = np.exp(lg)
        return e / e.sum(axis=1, keepdims=True)

    def to_json(self) -> dict[str, Any]:
        return {k: np.asarray(getattr(self, k)).round(6).tolist()
                for k in ("mean", "std", "w1", "b1", "w2", "b2")}

    @classmethod
    def from_json(cls, d: dict[str, Any]) -> MLP:
        try:
            return cls(**{k: np.asarray(d[k], dtype=np.float64) for k in ("mean", "std", "w1", "b1", "w2", "b2")})
        except (KeyError, TypeError, ValueError) as exc:
            raise InputError(f"gesture model: expected keys mean, std, w1, b1, w2, b2 ({exc})") from None


@dataclass(frozen=True)
class GestureResult:
    """``label`` ``"pointing"`` / ``"not_pointing"`` and the probability of pointing."""

    label: str
    score: float


class LandmarkGestureClassifier:
    """Pointing / not pointing from hand landmarks.

    Args:
        path: a JSON model written by the training command; default: the shipped one.
        threshold: probability of pointing above which the hand is pointing.
    """

    name = "landmarks"

    def __init__(self, path: str | Path | None = None, threshold: float = 0.5) -> None:
        if path is None:
            text = files("deixis").joinpath("data", "gesture_landmarks.json").read_text()
            source = "the shipped model"
        else:
            p = Path(path)
            text = read_text(p, "gesture model")
            source = str(p)
        data = parse_structured(text, f"gesture model {source}", "json")
        self.model = MLP.from_json(data["mlp"] if "mlp" in data else data)
        self.meta = {k: v for k, v in data.items() if k != "mlp"}
        self.threshold = float(threshold)

    def predict_landmarks(self, landmarks: np.ndarray) -> np.ndarray:
        """Probability of pointing for (21, 2) or (N, 21, 2) landmarks: (N,)."""
        return self.model.proba(hand_features(landmarks))[:, 1]

    def __call__(self, image: np.ndarray | None, hand: HandDetection) -> GestureResult:
        if hand.landmarks_px is None:
            raise InputError("the landmark classifier needs hand landmarks; this detector gave none "
                             "(use the 'cnn' gesture classifier with box-only detectors)")
        p = float(self.predict_landmarks(hand.landmarks_px)[0])
        return GestureResult("pointing" if p >= self.threshold else "not_pointing", p)


GestureFn = Callable[[np.ndarray | None, HandDetection], GestureResult]


def _cnn(**kwargs: Any) -> GestureFn:
    from deixis.perception.gesture_cnn import CnnGestureClassifier

    return CnnGestureClassifier(**kwargs)


GESTURE_CLASSIFIERS: dict[str, Callable[..., GestureFn]] = {
    "landmarks": LandmarkGestureClassifier,
    "cnn": _cnn,
}


def get_gesture_classifier(spec: str | GestureFn = "landmarks", **kwargs: Any) -> GestureFn:
    """A gesture classifier by name (``landmarks``, ``cnn``) or a callable as given."""
    if callable(spec) and not isinstance(spec, str):
        return spec
    try:
        factory = GESTURE_CLASSIFIERS[spec]
    except KeyError:
        raise InputError(f"unknown gesture classifier {spec!r}; expected one of "
                         f"{sorted(GESTURE_CLASSIFIERS)} or a callable") from None
    return factory(**kwargs)
