"""Pointing-gesture classifiers: is this hand pointing?

- ``"landmarks"`` (default): a small MLP on hand-shape features of the 21 hand landmarks
  (:mod:`deixis.perception.hand_shape`: a hand-aligned frame and per-finger joint angles, so it
  does not care about the hand's in-plane rotation, size or handedness). Trained on real
  MediaPipe landmarks plus the common hand shapes built from them by per-finger edits
  (``deixis train-gesture --model landmarks``); its parameters ship in the package. Its
  answer is averaged over the hand and four views of it turned out of the image plane
  (:func:`pointing_probability`, the model's ``tta_squeeze_deg``).
- ``"cnn"``: the seed's two-class CNN on 64 x 64 grayscale crops, run from an ONNX file with
  onnxruntime (see :mod:`deixis.perception.gesture_cnn`).
- any callable ``fn(image, hand) -> GestureResult``.

Per the seed, both the one-finger form (thumb anywhere) and the flat hand (fingers extended
together, thumb flexed) count as pointing; victory, rock, L, OK, thumbs up and the other
common shapes do not.

A result's ``score`` is always the probability that the hand is pointing. Its ``label`` is
``"pointing"`` at or above the upper edge of the abstain band, ``"not_pointing"`` at or below
the lower edge, and ``"unclear"`` in between: a hand whose shape the classifier cannot tell
gets no gesture rather than a guess (only ``"pointing"`` starts a pointing estimate).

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
from deixis.perception.hand_shape import frontal_from_world, hand_features, squeezed_views
from deixis.perception.types import HandDetection

__all__ = [
    "Ensemble",
    "GestureResult",
    "LandmarkGestureClassifier",
    "MLP",
    "hand_features",
    "label_of",
    "pointing_probability",
]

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
        return np.asarray(h @ self.w2 + self.b2)

    def proba(self, x: np.ndarray) -> np.ndarray:
        """(N, 2) class probabilities: column 1 is *pointing*."""
        lg = self.logits(x)
        lg = lg - lg.max(axis=1, keepdims=True)
        e = np.exp(lg)
        return np.asarray(e / e.sum(axis=1, keepdims=True))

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
class Ensemble:
    """MLPs whose probabilities are averaged."""

    members: tuple[MLP, ...]

    def proba(self, x: np.ndarray) -> np.ndarray:
        """(N, 2) class probabilities: column 1 is *pointing*."""
        return np.asarray(np.mean([m.proba(x) for m in self.members], axis=0))

    def to_json(self) -> list[dict[str, Any]]:
        return [m.to_json() for m in self.members]

    @classmethod
    def from_json(cls, d: Any) -> Ensemble:
        if isinstance(d, dict):
            return cls((MLP.from_json(d),))
        if not isinstance(d, list) or not d:
            raise InputError("gesture model: expected 'mlps', a non-empty list of MLPs")
        return cls(tuple(MLP.from_json(m) for m in d))


def pointing_probability(model: MLP | Ensemble, landmarks: np.ndarray, features: str = "v2",
                         squeeze_deg: float = 0.0) -> np.ndarray:
    """(N,) probability of pointing for (21, 2) or (N, 21, 2) landmarks.

    With ``squeeze_deg`` > 0 the probability is averaged over the hand as seen and four views of
    it turned out of the image plane by that angle (:func:`~deixis.perception.hand_shape.squeezed_views`):
    test-time augmentation, chosen by the recipe's cross-validation (see the README).
    """
    if squeeze_deg <= 0:
        return np.asarray(model.proba(hand_features(landmarks, features))[:, 1])
    lm = np.asarray(landmarks, dtype=np.float64)
    lm = lm[None] if lm.ndim == 2 else lm
    if lm.ndim != 3 or lm.shape[1] != 21 or lm.shape[2] not in (2, 3):
        raise InputError(f"hand landmarks must have shape (21, 2) or (N, 21, 2), got {np.shape(landmarks)}")
    views = squeezed_views(lm[..., :2], squeeze_deg)  # hand_features checks finiteness
    p = model.proba(hand_features(views.reshape(-1, 21, 2), features))[:, 1]
    return np.asarray(p.reshape(len(views), -1).mean(axis=0))


@dataclass(frozen=True)
class GestureResult:
    """``label`` ``"pointing"`` / ``"not_pointing"`` / ``"unclear"`` and ``score``, the
    probability that the hand is pointing."""

    label: str
    score: float

    @property
    def display(self) -> str:
        """``"pointing 0.97"``, ``"not pointing 0.03"``, ``"unclear 0.55"`` (score = P(pointing))."""
        return f"{self.label.replace('_', ' ')} {self.score:.2f}"


def label_of(p: float, band: tuple[float, float] = (0.5, 0.5)) -> str:
    """The label for a probability of pointing with the abstain band ``(low, high)``."""
    if p >= band[1]:
        return "pointing"
    if p <= band[0]:
        return "not_pointing"
    return "unclear"


def _band(threshold: float | None, abstain: Any) -> tuple[float, float]:
    if threshold is not None:
        return (float(threshold), float(threshold))
    try:
        lo, hi = (float(v) for v in abstain)
    except (TypeError, ValueError):
        raise InputError(f"abstain band must be two probabilities (low, high), got {abstain!r}") from None
    if not 0.0 <= lo <= hi <= 1.0:
        raise InputError(f"abstain band must satisfy 0 <= low <= high <= 1, got ({lo}, {hi})")
    return (lo, hi)


class LandmarkGestureClassifier:
    """Pointing / not pointing / unclear from hand landmarks.

    Args:
        path: a JSON model written by the training command; default: the shipped one.
        threshold: a single probability of pointing to decide at (no abstain band); by
            default the model's abstain band is used.
        abstain: the band ``(low, high)`` of probabilities called ``"unclear"``; default: the
            model's (the shipped one: 0.3..0.7).
        use_world: True: classify a hand's 3D world landmarks, turned so the palm faces the
            camera (:func:`~deixis.perception.hand_shape.frontal_from_world`), when the detector
            gives them. Off by default: on the real recordings measured (see the README) it
            helped on resting hands at 2.3 m and hurt on a close index-up hand.
        squeeze_deg: average over the hand and four views of it turned out of the image plane by
            this angle (:func:`pointing_probability`); 0 turns it off; default: the model's
            (recipe key ``tta_squeeze_deg``; 0 for models trained without it).
    """

    name = "landmarks"

    def __init__(self, path: str | Path | None = None, threshold: float | None = None,
                 abstain: tuple[float, float] | None = None, use_world: bool = False,
                 squeeze_deg: float | None = None) -> None:
        self.use_world = bool(use_world)
        if path is None:
            text = files("deixis").joinpath("data", "gesture_landmarks.json").read_text()
            source = "the shipped model"
        else:
            p = Path(path)
            text = read_text(p, "gesture model")
            source = str(p)
        data = parse_structured(text, f"gesture model {source}", "json")
        self.model = Ensemble.from_json(data.get("mlps", data.get("mlp", data)))
        self.meta = {k: v for k, v in data.items() if k not in ("mlp", "mlps")}
        self.band = _band(threshold, abstain if abstain is not None else self.meta.get("abstain", (0.5, 0.5)))
        recipe = self.meta.get("recipe", {})
        self.features = str(recipe.get("features", "v2"))
        sq = recipe.get("tta_squeeze_deg", 0.0) if squeeze_deg is None else squeeze_deg
        try:
            self.squeeze_deg = float(sq or 0.0)
        except (TypeError, ValueError):
            raise InputError(f"squeeze_deg must be a number of degrees, got {sq!r}") from None
        if not 0.0 <= self.squeeze_deg < 90.0:
            raise InputError(f"squeeze_deg must be in [0, 90) degrees, got {self.squeeze_deg}")

    @property
    def threshold(self) -> float:
        """The middle of the abstain band."""
        return (self.band[0] + self.band[1]) / 2

    def predict_landmarks(self, landmarks: np.ndarray) -> np.ndarray:
        """Probability of pointing for (21, 2) or (N, 21, 2) landmarks: (N,)."""
        return pointing_probability(self.model, landmarks, self.features, self.squeeze_deg)

    def __call__(self, image: np.ndarray | None, hand: HandDetection) -> GestureResult:
        if hand.landmarks_px is None:
            raise InputError("the landmark classifier needs hand landmarks; this detector gave none "
                             "(use the 'cnn' gesture classifier with box-only detectors)")
        lm = hand.landmarks_px
        if self.use_world and hand.landmarks_world is not None:
            front = frontal_from_world(hand.landmarks_world)
            lm = front if front is not None else lm
        p = float(self.predict_landmarks(lm)[0])
        return GestureResult(label_of(p, self.band), p)


GestureFn = Callable[[np.ndarray | None, HandDetection], GestureResult]
