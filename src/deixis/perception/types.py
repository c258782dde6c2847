"""Detector output records: hands and people in one colour image (pixels)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from deixis.frame import Box

__all__ = ["Detections", "HandDetection", "PersonDetection"]


@dataclass(frozen=True, eq=False)
class HandDetection:
    """One detected hand.

    Attributes:
        box: pixel box.
        score: detector confidence, 0..1.
        handedness: ``"left"``, ``"right"`` or ``"unknown"``, the person's own hand.
        landmarks_px: (21, 2) float pixel (x, y) in :data:`HAND_LANDMARKS` order, or None.
        landmarks_rel_z: (21,) relative depth of the landmarks (MediaPipe's z, wrist = 0,
            same scale as x in pixels; negative toward the camera), or None.
        landmarks_world: (21, 3) metric hand-centred landmarks when the backend gives them.
        person: index into ``Detections.people`` after association, or None.
    """

    box: Box
    score: float
    handedness: str = "unknown"
    landmarks_px: np.ndarray | None = None
    landmarks_rel_z: np.ndarray | None = None
    landmarks_world: np.ndarray | None = None
    person: int | None = None


@dataclass(frozen=True, eq=False)
class PersonDetection:
    """One detected person.

    Attributes:
        box: pixel box.
        score: confidence, 0..1.
        keypoints_px: keypoint name -> (x, y) pixels (:data:`BODY_KEYPOINTS` names).
        visibility: keypoint name -> 0..1.
        keypoints_world: name -> (3,) metric body-centred coordinates when the backend has them.
        mask: (H, W) bool person mask, or None.
    """

    box: Box
    score: float
    keypoints_px: dict[str, np.ndarray] = field(default_factory=dict)
    visibility: dict[str, float] = field(default_factory=dict)
    keypoints_world: dict[str, np.ndarray] = field(default_factory=dict)
    mask: np.ndarray | None = None


@dataclass(frozen=True, eq=False)
class Detections:
    """Hands and people found in one image, and the time it took."""

    hands: tuple[HandDetection, ...] = ()
    people: tuple[PersonDetection, ...] = ()
    timing_ms: dict[str, float] = field(default_factory=dict)
