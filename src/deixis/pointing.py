"""From a raw RGB-D frame to the pointing direction of every pointing hand (the first system end
to end): detect hands and people in RGB, classify each hand's gesture, and for the pointing ones
segment the hand in depth and estimate its direction, the sign from the associated person.

Stages not needed are not run: no 3D work for hands that are not pointing.

Example:
    >>> from deixis.perception import get_detector
    >>> det = get_detector("mediapipe", static_image_mode=True)  # doctest: +SKIP
    >>> report = find_pointing_hands(frame, det)  # doctest: +SKIP
    >>> [h.direction.estimate.direction for h in report.hands if h.direction]  # doctest: +SKIP
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from deixis.camera import Intrinsics, backproject
from deixis.estimate import HandDirection, estimate_hand_direction
from deixis.frame import RGBDFrame
from deixis.perception import Detector, associate, get_gesture_classifier
from deixis.perception.gesture import GestureFn, GestureResult
from deixis.perception.types import Detections, HandDetection, PersonDetection

__all__ = ["FrameReport", "HandReport", "find_pointing_hands", "hand_direction", "lift_pixel"]


@dataclass(frozen=True, eq=False)
class HandReport:
    """One detected hand: its detection, gesture and (when pointing) direction."""

    detection: HandDetection
    gesture: GestureResult
    direction: HandDirection | None = None


@dataclass(frozen=True, eq=False)
class FrameReport:
    """All hands of a frame, the people, and per-stage times (ms)."""

    hands: tuple[HandReport, ...]
    detections: Detections
    timing_ms: dict[str, float] = field(default_factory=dict)

    @property
    def pointing(self) -> tuple[HandReport, ...]:
        return tuple(h for h in self.hands if h.gesture.label == "pointing")


def lift_pixel(depth_z: np.ndarray, intr: Intrinsics, uv: np.ndarray, radius: int = 3) -> np.ndarray | None:
    """The 3D camera-frame point at a pixel, from the median valid depth of a small patch."""
    u, v = int(round(float(uv[0]))), int(round(float(uv[1])))
    h, w = depth_z.shape
    if not (0 <= u < w and 0 <= v < h):
        return None
    patch = depth_z[max(v - radius, 0) : v + radius + 1, max(u - radius, 0) : u + radius + 1]
    vals = patch[patch > 0]
    if vals.size == 0:
        return None
    z = float(np.median(vals))
    return backproject(np.array([u, v], float), z, intr)


def hand_direction(frame: RGBDFrame, hand: HandDetection, person: PersonDetection | None, *,
                   method: str | None = None, **estimate_kwargs: Any) -> HandDirection:
    """The first system's 3D direction of one detected hand: its box segmented in depth, the sign
    from its person (box or mask) and from where the arm leaves the box (the wrist landmark
    lifted with depth)."""
    arm = None
    if hand.landmarks_px is not None:
        arm = lift_pixel(frame.depth_z, frame.camera.intrinsics, hand.landmarks_px[0])
    return estimate_hand_direction(
        frame, hand.box, human_box=person.box if person is not None else None,
        human_mask=person.mask if person is not None else None, method=method, arm_point=arm,
        **estimate_kwargs)


def find_pointing_hands(frame: RGBDFrame, detector: Detector, classifier: str | GestureFn = "landmarks",
                        *, method: str | None = None, detections: Detections | None = None,
                        **estimate_kwargs: Any) -> FrameReport:
    """Detect, classify and estimate (see the module docstring).

    Args:
        frame: the registered RGB-D frame.
        detector: a detector (see :func:`deixis.perception.get_detector`).
        classifier: gesture classifier name or callable.
        method: direction method.
        detections: reuse detections made already (the detector is then not run).
        **estimate_kwargs: passed to :func:`deixis.estimate.estimate_hand_direction`.
    """
    t0 = time.perf_counter()
    det = detections if detections is not None else detector.detect(frame.color)
    det = associate(det)
    t1 = time.perf_counter()
    clf = get_gesture_classifier(classifier)
    gestures = [clf(frame.color, h) for h in det.hands]
    t2 = time.perf_counter()
    hands = []
    for h, g in zip(det.hands, gestures, strict=True):
        hd = None
        if g.label == "pointing":
            person = det.people[h.person] if h.person is not None else None
            hd = hand_direction(frame, h, person, method=method, **estimate_kwargs)
        hands.append(HandReport(h, g, hd))
    t3 = time.perf_counter()
    timing = {"detect": (t1 - t0) * 1e3, "classify": (t2 - t1) * 1e3, "direction": (t3 - t2) * 1e3,
              "total": (t3 - t0) * 1e3}
    for k, v in det.timing_ms.items():
        timing[f"detect_{k}"] = v
    return FrameReport(tuple(hands), det, timing)
