"""The embedded default detector: MediaPipe 0.10.14's legacy solutions (models ship in the wheel).

- ``solutions.hands``: up to ``max_hands`` hands, 21 landmarks each, handedness;
- ``solutions.pose``: BlazePose's 33 keypoints per person (one per run: several people by
  :mod:`deixis.perception.mediapipe_people`) (``model_complexity=1`` only: 0 and 2
  download their models at run time, which fails offline, so they are refused here);
- ``solutions.selfie_segmentation``: a person mask.

**Handedness.** MediaPipe Hands labels hands *assuming a mirrored (selfie) image*. A robot's
camera is not mirrored, so by default (``mirrored=False``) deixis swaps MediaPipe's label and
reports the person's own left or right hand. Pose keypoints are anatomical either way.

Video mode (``static_image_mode=False``) tracks between frames of a stream; static mode runs the
detectors on every image.

**Close-up photos.** In static mode, when the first pass finds fewer than ``max_hands`` hands,
a second pass runs a hand graph of lower detection confidence on the image padded on every side
(edge pixels repeated), so a hand that fills the photo or runs off its border still has context
for MediaPipe's palm detector; hands it finds that do not overlap a first-pass hand are added.

Example:
    >>> det = MediaPipeDetector(static_image_mode=True)  # doctest: +SKIP
    >>> found = det.detect(rgb_image)  # doctest: +SKIP
    >>> [h.handedness for h in found.hands]  # doctest: +SKIP
"""

from __future__ import annotations

import logging
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from typing import Any

import cv2
import numpy as np

from deixis._deps import require
from deixis.errors import InputError
from deixis.frame import Box, check_color
from deixis.perception.mediapipe_people import MultiPersonPose
from deixis.perception.types import Detections, HandDetection, PersonDetection

__all__ = ["MediaPipeDetector"]

log = logging.getLogger(__name__)


def _mp() -> Any:
    mp = require("mediapipe", "mediapipe")
    version = getattr(mp, "__version__", "?")
    if not hasattr(mp, "solutions"):
        raise InputError(
            f"mediapipe {version} has no legacy solutions (releases 0.10.30 and later ship no "
            f"models); install the embedded default with: pip install 'deixis[mediapipe]' "
            f"(mediapipe==0.10.14)"
        )
    return mp


def _hands_graph(mp: Any, *, static: bool, max_hands: int, palm_complexity: int, landmark_complexity: int,
                 min_detection_confidence: float, min_tracking_confidence: float) -> Any:
    """``solutions.hands.Hands``, or, when the palm detector and the landmark model differ in
    complexity, the same shipped graph with the palm detector given its own complexity (the
    legacy API ties both to one ``model_complexity``)."""
    if palm_complexity == landmark_complexity:
        return mp.solutions.hands.Hands(static_image_mode=static, max_num_hands=max_hands,
                                        model_complexity=landmark_complexity,
                                        min_detection_confidence=min_detection_confidence,
                                        min_tracking_confidence=min_tracking_confidence)
    import os

    from mediapipe.framework import calculator_pb2
    from mediapipe.python.solution_base import SolutionBase
    from mediapipe.python.solutions import hands as mp_hands

    cfg = calculator_pb2.CalculatorGraphConfig()
    root = os.sep.join(os.path.abspath(mp_hands.__file__).split(os.sep)[:-4])  # as SolutionBase: site-packages
    with open(os.path.join(root, mp_hands._BINARYPB_FILE_PATH), "rb") as f:
        cfg.ParseFromString(f.read())
    palm = [n for n in cfg.node if n.calculator == "PalmDetectionCpu"]
    if len(palm) != 1:
        raise InputError(f"mediapipe {getattr(mp, '__version__', '?')}: the hand graph has no single palm "
                         f"detector; use one hand_model_complexity for both models")
    del palm[0].input_side_packet[:]
    palm[0].input_side_packet.append("MODEL_COMPLEXITY:palm_model_complexity")
    cfg.input_side_packet.append("PALM_MODEL_COMPLEXITY:palm_model_complexity")
    return SolutionBase(
        graph_config=cfg,
        side_inputs={"model_complexity": landmark_complexity, "palm_model_complexity": palm_complexity,
                     "num_hands": max_hands, "use_prev_landmarks": not static},
        calculator_params={"palmdetectioncpu__TensorsToDetectionsCalculator.min_score_thresh": min_detection_confidence,
                           "handlandmarkcpu__ThresholdingCalculator.threshold": min_tracking_confidence},
        outputs=["multi_hand_landmarks", "multi_hand_world_landmarks", "multi_handedness"])


class MediaPipeDetector:
    """Hands, several people's poses and a person mask from MediaPipe's legacy solutions.

    Args:
        static_image_mode: True for unrelated images, False for a video stream (tracking).
        max_hands: most hands to find.
        pose: run the pose model (skip it when only hands are needed).
        segmentation: compute a person mask (selfie segmentation).
        pose_model_complexity: must be 1 (see the module docstring).
        hand_model_complexity: 0 (lite) or 1 (full); both ship in the wheel.
        hand_landmark_complexity: the hand landmark model's complexity when it differs from the
            palm detector's (``hand_model_complexity``); None: the same.
        min_detection_confidence, min_tracking_confidence: MediaPipe's thresholds.
        mirrored: True when images are mirrored (selfie view): MediaPipe's handedness is then
            taken as is.
        concurrent: run hands and pose in two threads (MediaPipe releases the GIL).
        second_pass: run the padded low-confidence second hand pass (default: in static mode).
        second_pass_confidence: its detection confidence.
        pad_frac: its padding on each side, as a fraction of the image's longer side.
        pose_every: run the pose model on every N-th frame only and reuse its last result in
            between (video mode: a body moves less between frames than a hand changes shape).
        max_people: most people to find (:mod:`deixis.perception.mediapipe_people`: the
            one-person pose model run again with found people blanked, and one tracking graph
            per person in video mode).
        discover_every: in video mode, look for new people every N frames while fewer than
            ``max_people`` are tracked.
    """

    name = "mediapipe"

    def __init__(self, *, static_image_mode: bool = False, max_hands: int = 2, pose: bool = True,
                 segmentation: bool = False, pose_model_complexity: int = 1,
                 hand_model_complexity: int = 1, hand_landmark_complexity: int | None = None,
                 min_detection_confidence: float = 0.5,
                 min_tracking_confidence: float = 0.5, mirrored: bool = False,
                 concurrent: bool = False, pose_every: int = 1, max_people: int = 2,
                 discover_every: int = 10, second_pass: bool | None = None,
                 second_pass_confidence: float = 0.2, pad_frac: float = 0.25) -> None:
        if pose_model_complexity != 1:
            raise InputError(
                f"pose_model_complexity must be 1: MediaPipe 0.10.14 downloads the models for 0 "
                f"and 2 at run time, which fails offline; got {pose_model_complexity}"
            )
        lm_complexity = hand_model_complexity if hand_landmark_complexity is None else hand_landmark_complexity
        if hand_model_complexity not in (0, 1) or lm_complexity not in (0, 1):
            raise InputError(f"hand_model_complexity and hand_landmark_complexity must be 0 or 1, got "
                             f"{hand_model_complexity} and {hand_landmark_complexity}")
        if not 1 <= max_hands <= 16:
            raise InputError(f"max_hands must be in 1..16, got {max_hands}")
        if not 0.0 < second_pass_confidence <= 1.0 or not 0.0 <= pad_frac <= 1.0:
            raise InputError(f"second_pass_confidence must be in (0, 1] and pad_frac in [0, 1], "
                             f"got {second_pass_confidence} and {pad_frac}")
        mp = _mp()
        self.mirrored = mirrored
        self.max_hands = max_hands
        self.pad_frac = pad_frac
        self._hands2 = (
            mp.solutions.hands.Hands(static_image_mode=True, max_num_hands=max_hands,
                                     model_complexity=hand_model_complexity,
                                     min_detection_confidence=second_pass_confidence)
            if (static_image_mode if second_pass is None else second_pass) else None
        )
        self._hands = _hands_graph(mp, static=static_image_mode, max_hands=max_hands,
                                   palm_complexity=hand_model_complexity, landmark_complexity=lm_complexity,
                                   min_detection_confidence=min_detection_confidence,
                                   min_tracking_confidence=min_tracking_confidence)
        if isinstance(max_people, bool) or not isinstance(max_people, int) or not 1 <= max_people <= 8:
            raise InputError(f"max_people must be a whole number in 1..8, got {max_people!r}")
        self._pose = (
            MultiPersonPose(max_people=max_people, static_image_mode=static_image_mode,
                            discover_every=discover_every, min_detection_confidence=min_detection_confidence,
                            min_tracking_confidence=min_tracking_confidence, mp=mp)
            if pose else None
        )
        self._seg = mp.solutions.selfie_segmentation.SelfieSegmentation(model_selection=0) if segmentation else None
        self._pool = ThreadPoolExecutor(max_workers=2) if concurrent and pose else None
        self._lock = threading.Lock()
        if isinstance(pose_every, bool) or not isinstance(pose_every, int) or pose_every < 1:
            raise InputError(f"pose_every must be a whole number >= 1, got {pose_every!r}")
        self.pose_every = 1 if static_image_mode else pose_every
        self._frame_no = 0
        self._last_people: tuple[PersonDetection, ...] = ()

    # ----------------------------------------------------------------------------------------
    def close(self) -> None:
        """Release the MediaPipe graphs."""
        for g in (self._hands, self._hands2, self._pose, self._seg):
            if g is not None:
                g.close()
        if self._pool is not None:
            self._pool.shutdown(wait=False)

    def __enter__(self) -> MediaPipeDetector:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # ----------------------------------------------------------------------------------------
    def _run_hands(self, rgb: np.ndarray) -> tuple[tuple[HandDetection, ...], float]:
        t0 = time.perf_counter()
        hands = self._hands_of(self._hands.process(rgb), rgb.shape[1], rgb.shape[0])
        if self._hands2 is not None and len(hands) < self.max_hands:
            h, w = rgb.shape[:2]
            pad = int(round(self.pad_frac * max(h, w)))
            big = cv2.copyMakeBorder(rgb, pad, pad, pad, pad, cv2.BORDER_REPLICATE) if pad else rgb
            extra = self._hands_of(self._hands2.process(big), big.shape[1], big.shape[0], pad, (w, h))
            for e in extra:
                if len(hands) < self.max_hands and all(e.box.iou(k.box) < 0.3 for k in hands):
                    hands = (*hands, e)
        return hands, (time.perf_counter() - t0) * 1e3

    def _hands_of(self, res: Any, w: int, h: int, pad: int = 0,
                  clip: tuple[int, int] | None = None) -> tuple[HandDetection, ...]:
        """Hand detections from a MediaPipe result on a (padded) image of size w x h."""
        hands = []
        for i, lms in enumerate(res.multi_hand_landmarks or []):
            pts = np.array([[lm.x * w - pad, lm.y * h - pad, lm.z * w] for lm in lms.landmark],
                           dtype=np.float64)
            label, score = "unknown", 0.0
            if res.multi_handedness and i < len(res.multi_handedness):
                c = res.multi_handedness[i].classification[0]
                label, score = c.label.lower(), float(c.score)
                if not self.mirrored:  # MediaPipe assumes a selfie view: swap for a robot camera
                    label = {"left": "right", "right": "left"}.get(label, label)
            world = None
            if res.multi_hand_world_landmarks and i < len(res.multi_hand_world_landmarks):
                world = np.array([[lm.x, lm.y, lm.z] for lm in res.multi_hand_world_landmarks[i].landmark])
            x0, y0 = pts[:, :2].min(axis=0)
            x1, y1 = pts[:, :2].max(axis=0)
            m = 0.1 * max(x1 - x0, y1 - y0)
            box = Box.from_xyxy((x0 - m, y0 - m, x1 + m, y1 + m)).clip(*(clip or (w, h)))
            if box.area == 0:
                continue
            hands.append(HandDetection(box, score, label, pts[:, :2], pts[:, 2], world))
        return tuple(hands)

    def _run_pose(self, rgb: np.ndarray) -> tuple[tuple[PersonDetection, ...], float]:
        t0 = time.perf_counter()
        if self._pose is None:
            return (), 0.0
        out = []
        for p in self._pose.process(rgb):
            score = float(np.mean([p.visibility[n] for n in ("left_shoulder", "right_shoulder", "nose")]))
            out.append(PersonDetection(p.box, score, p.keypoints_px, p.visibility, p.keypoints_world))
        return tuple(out), (time.perf_counter() - t0) * 1e3

    def detect(self, rgb: np.ndarray) -> Detections:
        """Detect hands and people in an (H, W, 3) uint8 RGB image.

        Returns:
            :class:`Detections` with per-stage ``timing_ms`` (``hands``, ``pose``, ``mask``,
            ``total``). An image with nobody in it gives empty tuples.
        """
        check_color(rgb, "image")
        img = np.ascontiguousarray(rgb)
        t0 = time.perf_counter()
        with self._lock:  # a MediaPipe graph must not run two frames at once
            run_pose = self._frame_no % self.pose_every == 0
            self._frame_no += 1
            if self._pool is not None and run_pose:
                fut = self._pool.submit(self._run_pose, img)
                hands, t_h = self._run_hands(img)
                people, t_p = fut.result()
            else:
                hands, t_h = self._run_hands(img)
                people, t_p = self._run_pose(img) if run_pose else (self._last_people, 0.0)
            self._last_people = people
            t_m = 0.0
            if self._seg is not None and people:
                t1 = time.perf_counter()
                mask = self._seg.process(img).segmentation_mask > 0.5
                t_m = (time.perf_counter() - t1) * 1e3
                people = tuple(PersonDetection(p.box, p.score, p.keypoints_px, p.visibility,
                                               p.keypoints_world, mask) for p in people)
        return Detections(hands, people, {"hands": t_h, "pose": t_p, "mask": t_m,
                                          "total": (time.perf_counter() - t0) * 1e3})
