"""Building a pointing-gesture crop data set (the seed's classification layout) from real video
with reference keypoints and from the synthetic generator.

- Real: every frame of a hand video with per-frame 21-keypoint references (e.g. the tfjs
  ``asl_hand`` video and its ``asl_hand.full.json``) and photos with reference keypoints. The
  crop is the keypoints' box plus a margin; the label comes from the landmark classifier run on
  the *reference* keypoints (so no detector error enters the labels).
- Synthetic: the generator's pointing hands (label pointing) and relaxed hands (not pointing).

Frames are split into train / val / test in contiguous blocks (70 / 15 / 15) of the video, and
the frames within ``gap`` (2% of the video) of a block boundary are left out, so no split holds
a neighbour of another split's frame.

Example:
    >>> counts = write_gesture_set("gestures", video="asl_hand.25fps.mp4",
    ...                            video_keypoints="asl_hand.full.json")  # doctest: +SKIP
"""

from __future__ import annotations

import json
import logging
from collections.abc import Iterator
from pathlib import Path

import cv2
import numpy as np

from deixis.errors import InputError
from deixis.frame import Box
from deixis.perception.gesture import LandmarkGestureClassifier

__all__ = ["synthetic_crops", "video_crops", "write_gesture_set"]

log = logging.getLogger(__name__)


def _box_of(points: np.ndarray, w: int, h: int, margin: float = 0.15) -> Box:
    x0, y0 = points.min(axis=0)
    x1, y1 = points.max(axis=0)
    pad = margin * max(x1 - x0, y1 - y0)
    return Box.from_xyxy((x0 - pad, y0 - pad, x1 + pad, y1 + pad)).clip(w, h)


def video_crops(video: str | Path, keypoints_json: str | Path, *, stride: int = 1,
                classifier: LandmarkGestureClassifier | None = None) -> Iterator[tuple[np.ndarray, int, float]]:
    """(RGB crop, label, position 0..1 in the video) for every ``stride``-th frame."""
    vp, kp = Path(video), Path(keypoints_json)
    if not vp.is_file():
        raise InputError(f"video {vp} does not exist")
    try:
        ref = np.asarray(json.loads(kp.read_text(encoding="utf-8")), dtype=np.float64)
    except (OSError, json.JSONDecodeError, UnicodeDecodeError, ValueError) as exc:
        raise InputError(f"keypoints {kp}: expected a JSON list of 21 x 3 arrays per frame ({exc})") from None
    if ref.ndim != 3 or ref.shape[1:] != (21, 3):
        raise InputError(f"keypoints {kp}: expected shape (frames, 21, 3), got {ref.shape}")
    clf = classifier or LandmarkGestureClassifier()
    cap = cv2.VideoCapture(str(vp))
    if not cap.isOpened():
        raise InputError(f"video {vp} could not be opened")
    try:
        i = 0
        while True:
            ok, bgr = cap.read()
            if not ok or i >= len(ref):
                break
            if i % stride == 0:
                rgb = cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)
                pts = ref[i, :, :2]
                b = _box_of(pts, rgb.shape[1], rgb.shape[0])
                if b.area > 0:
                    p = float(clf.predict_landmarks(pts)[0])
                    yield rgb[b.y0 : b.y1, b.x0 : b.x1].copy(), int(p >= 0.5), i / len(ref)
            i += 1
    finally:
        cap.release()


def synthetic_crops(count: int, seed: int = 0) -> Iterator[tuple[np.ndarray, int, float]]:
    """(RGB crop, label, position 0..1): pointing hands and relaxed (not pointing) hands."""
    from deixis.synth import render_pointing_scene

    for i in range(count):
        s = render_pointing_scene(seed=[seed, i])
        img = s.frame.color
        h, w = img.shape[:2]
        hand = s.truth.hand
        b = hand.hand_box
        if b is not None and b.area >= 64:
            yield img[b.y0 : b.y1, b.x0 : b.x1].copy(), 1, i / count
        other = "left" if hand.arm == "right" else "right"
        m = s.mask_of(f"p{hand.person}/{other}_hand_relaxed")
        if m.sum() >= 40:
            vs, us = np.nonzero(m)
            rb = _box_of(np.c_[us, vs].astype(float), w, h)
            yield img[rb.y0 : rb.y1, rb.x0 : rb.x1].copy(), 0, i / count


def _split_of(pos: float, gap: float = 0.02) -> str | None:
    """The split of a position 0..1 in a capture; None within ``gap`` of a block boundary."""
    if any(abs(pos - edge) < gap for edge in (0.7, 0.85)):
        return None
    return "train" if pos < 0.7 else ("val" if pos < 0.85 else "test")


def write_gesture_set(out: str | Path, *, video: str | Path | None = None,
                      video_keypoints: str | Path | None = None, video_stride: int = 1,
                      synthetic: int = 0, seed: int = 0) -> dict[str, dict[str, int]]:
    """Write crops to ``out/{train,val,test}/{pointing,non_pointing}/``; returns the counts."""
    root = Path(out)
    counts: dict[str, dict[str, int]] = {}
    sources = []
    if video is not None:
        if video_keypoints is None:
            raise InputError("video_keypoints is needed with a video")
        sources.append(("video", video_crops(video, video_keypoints, stride=video_stride)))
    if synthetic:
        sources.append(("synth", synthetic_crops(synthetic, seed)))
    if not sources:
        raise InputError("give a video with keypoints and/or a number of synthetic crops")
    for name, it in sources:
        for k, (crop, label, pos) in enumerate(it):
            split = _split_of(pos)
            if split is None:
                continue
            cls = "pointing" if label else "non_pointing"
            d = root / split / cls
            d.mkdir(parents=True, exist_ok=True)
            cv2.imwrite(str(d / f"{name}_{k:05d}.png"), cv2.cvtColor(crop, cv2.COLOR_RGB2BGR))
            counts.setdefault(split, {}).setdefault(cls, 0)
            counts[split][cls] += 1
    log.info("gesture set written to %s: %s", root, counts)
    return counts
