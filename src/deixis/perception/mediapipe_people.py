"""Several people with MediaPipe's one-person pose model.

MediaPipe 0.10.14's legacy ``solutions.pose`` finds one person per image. deixis finds more:

- **Discovery** (every image in static mode; in video mode on the first frame and every
  ``discover_every`` frames while fewer than ``max_people`` are tracked): run the static pose
  graph, blank the person it found (their box, widened for the arms) with the image's mean
  colour, and run it again, until nobody more is found or ``max_people`` are.
- **Tracking** (video mode): every person found gets a video-mode pose graph of their own, fed a
  crop around where they were in the previous frame (widened so a pointing arm stays inside),
  the graphs of several people running in parallel threads; a person the graph loses is dropped
  and found again by the next discovery.

Each person is returned as pixel keypoints of the full image (:data:`BODY_KEYPOINTS` names),
visibilities and MediaPipe's metric world landmarks.

Example:
    >>> people = MultiPersonPose(max_people=2, static_image_mode=True, mp=mediapipe).process(rgb)  # doctest: +SKIP
    >>> [p.box for p in people]  # doctest: +SKIP
"""

from __future__ import annotations

import logging
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from deixis.frame import Box
from deixis.perception.keypoints import BODY_KEYPOINTS

__all__ = ["MultiPersonPose", "PosePerson"]

log = logging.getLogger(__name__)

_MIN_VIS = 0.3


@dataclass(frozen=True, eq=False)
class PosePerson:
    """One person's pose: full-image pixel keypoints, visibilities, world landmarks, box."""

    keypoints_px: dict[str, np.ndarray]
    visibility: dict[str, float]
    keypoints_world: dict[str, np.ndarray] = field(default_factory=dict)
    box: Box = field(default_factory=lambda: Box(0, 0, 1, 1))


def _to_person(res: Any, x0: int, y0: int, w: int, h: int, img_w: int, img_h: int) -> PosePerson | None:
    if res.pose_landmarks is None:
        return None
    lms = res.pose_landmarks.landmark
    kp = {n: np.array([x0 + lms[i].x * w, y0 + lms[i].y * h]) for i, n in enumerate(BODY_KEYPOINTS)}
    vis = {n: float(lms[i].visibility) for i, n in enumerate(BODY_KEYPOINTS)}
    world: dict[str, np.ndarray] = {}
    if res.pose_world_landmarks is not None:
        wl = res.pose_world_landmarks.landmark
        world = {n: np.array([wl[i].x, wl[i].y, wl[i].z]) for i, n in enumerate(BODY_KEYPOINTS)}
    pts = np.array([kp[n] for n in BODY_KEYPOINTS if vis[n] > _MIN_VIS] or list(kp.values()))
    bx0, by0 = pts.min(axis=0)
    bx1, by1 = pts.max(axis=0)
    pad = 0.08 * max(bx1 - bx0, by1 - by0)
    box = Box.from_xyxy((bx0 - pad, by0 - pad, bx1 + pad, by1 + pad)).clip(img_w, img_h)
    return PosePerson(kp, vis, world, box)


def _widen(box: Box, img_w: int, img_h: int, side: float = 0.6, vertical: float = 0.25,
           min_px: int = 96) -> Box:
    """The box widened by ``side`` of its width left and right (arms) and ``vertical`` of its
    height above and below, at least ``min_px`` square, inside the image."""
    w, h = max(box.width, 1), max(box.height, 1)
    cx, cy = box.center
    half_w = max(w * (0.5 + side), min_px / 2)
    half_h = max(h * (0.5 + vertical), min_px / 2)
    return Box.from_xyxy((cx - half_w, cy - half_h, cx + half_w, cy + half_h)).clip(img_w, img_h)


def _overlaps(a: Box, others: list[Box], max_iou: float = 0.3) -> bool:
    return any(a.iou(b) > max_iou for b in others)


class MultiPersonPose:
    """Up to ``max_people`` poses per image (see the module docstring).

    Args:
        max_people: most people to find (1 behaves like plain MediaPipe pose).
        static_image_mode: True: discovery on every image; False: track each person.
        discover_every: in video mode, look for new people every N frames while fewer than
            ``max_people`` are tracked.
        min_detection_confidence, min_tracking_confidence: MediaPipe's thresholds.
        mp: the imported ``mediapipe`` module (0.10.14, with its legacy solutions).
    """

    def __init__(self, *, max_people: int = 2, static_image_mode: bool = False, discover_every: int = 10,
                 min_detection_confidence: float = 0.5, min_tracking_confidence: float = 0.5,
                 mp: Any) -> None:
        self._mp = mp
        self.max_people = max_people
        self.static = static_image_mode
        self.discover_every = max(int(discover_every), 1)
        self._conf = (min_detection_confidence, min_tracking_confidence)
        self._static_graph = self._graph(static=True)
        self._tracks: list[tuple[Any, Box]] = []
        self._frame_no = 0
        self._pool = ThreadPoolExecutor(max_workers=max_people) if max_people > 1 and not static_image_mode else None

    def _graph(self, *, static: bool) -> Any:
        return self._mp.solutions.pose.Pose(
            static_image_mode=static, model_complexity=1, smooth_landmarks=True, enable_segmentation=False,
            min_detection_confidence=self._conf[0], min_tracking_confidence=self._conf[1])

    def close(self) -> None:
        """Release every MediaPipe graph."""
        self._static_graph.close()
        for g, _ in self._tracks:
            g.close()
        self._tracks = []
        if self._pool is not None:
            self._pool.shutdown(wait=True)
            self._pool = None

    # ----------------------------------------------------------------------------------------
    def _discover(self, rgb: np.ndarray, known: list[Box], room: int) -> list[PosePerson]:
        h, w = rgb.shape[:2]
        img = rgb
        fill = rgb.reshape(-1, 3).mean(axis=0).astype(np.uint8)
        if known:
            img = rgb.copy()
            for b in known:
                img[b.y0:b.y1, b.x0:b.x1] = fill
        found: list[PosePerson] = []
        for _ in range(room):
            p = _to_person(self._static_graph.process(np.ascontiguousarray(img)), 0, 0, w, h, w, h)
            if p is None or _overlaps(p.box, known + [q.box for q in found]):
                break
            found.append(p)
            b = _widen(p.box, w, h, side=0.15, vertical=0.05)
            if img is rgb:
                img = rgb.copy()
            img[b.y0:b.y1, b.x0:b.x1] = fill
        return found

    def process(self, rgb: np.ndarray) -> list[PosePerson]:
        """The people in one (H, W, 3) uint8 RGB image, left to right."""
        h, w = rgb.shape[:2]
        if self.static:
            return sorted(self._discover(rgb, [], self.max_people), key=lambda p: p.box.center[0])
        people: list[PosePerson] = []
        kept: list[tuple[Any, Box]] = []

        def track(gc: tuple[Any, Box]) -> PosePerson | None:
            graph, crop = gc
            sub = np.ascontiguousarray(rgb[crop.y0:crop.y1, crop.x0:crop.x1])
            return _to_person(graph.process(sub), crop.x0, crop.y0, crop.width, crop.height, w, h)

        # each person's graph in its own thread (MediaPipe releases the GIL while it runs)
        found = list(self._pool.map(track, self._tracks)) if self._pool and len(self._tracks) > 1 \
            else [track(gc) for gc in self._tracks]
        for (graph, _crop), p in zip(self._tracks, found, strict=True):
            if p is None or _overlaps(p.box, [q.box for q in people], 0.5):
                graph.close()
                continue
            people.append(p)
            kept.append((graph, _widen(p.box, w, h)))
        self._tracks = kept
        if len(people) < self.max_people and (not people or self._frame_no % self.discover_every == 0):
            for p in self._discover(rgb, [_widen(q.box, w, h, 0.1, 0.05) for q in people],
                                    self.max_people - len(people)):
                people.append(p)
                self._tracks.append((self._graph(static=False), _widen(p.box, w, h)))
        self._frame_no += 1
        return sorted(people, key=lambda p: p.box.center[0])
