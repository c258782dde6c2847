"""The pipeline: one object from frames to pointing events.

    source -> RGBDFrame -> detect -> classify -> lift -> rays -> resolve -> episodes -> events

``Pipeline.process(frame)`` returns a :class:`FrameResult` (per-stage timing in
``timing_ms``); ``Pipeline.run(source, sinks)`` streams a source through it. Stages that are not
needed are skipped: no pose model or 3D lift when only ``hand_geometry`` rays are asked for, no
3D hand work for hands that are not pointing. Every frame produces a heartbeat event (every
``heartbeat_every`` frames), so consumers know the system is alive when nobody points.

Example:
    >>> from deixis.sources.synthetic import SyntheticSequenceSource
    >>> p = Pipeline(PipelineConfig(detector="truth", gesture="truth"))
    >>> results = list(p.run(SyntheticSequenceSource(frames=3)))  # doctest: +SKIP
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from deixis.camera import transform_directions, transform_points
from deixis.direction.landmarks import index_finger_ray
from deixis.direction.skeleton import Ray, assemble_rays, hand_ray, joint_sigma_m
from deixis.errors import DeixisError, InputError
from deixis.frame import RGBDFrame
from deixis.pipeline.config import PipelineConfig
from deixis.pipeline.episodes import EpisodeStage
from deixis.pipeline.streaming import stream
from deixis.pipeline.types import Event, FrameResult, Heartbeat, PointingRay
from deixis.recognition import ArmDecider, ArmState, arm_features
from deixis.referencing.core import Resolved, resolve
from deixis.sources.base import SourceItem
from deixis.temporal import EpisodeTracker, PersonTracker

if TYPE_CHECKING:
    from deixis.calibration import CalibrationProfile
    from deixis.estimate import HandDirection
    from deixis.lift import Skeleton3D
    from deixis.outputs.base import Sink
    from deixis.perception import Detector
    from deixis.perception.gesture import GestureFn, GestureResult
    from deixis.perception.types import Detections, HandDetection
    from deixis.pointing import HandReport
    from deixis.targets import Scene

__all__ = ["Pipeline"]

log = logging.getLogger(__name__)

Key = tuple[int, str]  # (person track id, arm)

_IMAGE_DOWN = np.array([0.0, 1.0, 0.0])  # the camera frame's image-down axis (OpenCV)
#: the body keypoints the rays and the arm decision use (the rest are not lifted to 3D)
LIFTED_JOINTS = frozenset(
    {"nose", "left_eye", "right_eye"}
    | {f"{s}_{j}" for s in ("left", "right") for j in ("shoulder", "elbow", "wrist", "index", "hip", "knee")})


def _arm_key(hand: HandDetection, ids: list[int]) -> Key:
    """(person track id or -1, the hand's arm or ``unknown``) of a detected hand."""
    arm = hand.handedness if hand.handedness in ("left", "right") else "unknown"
    return (ids[hand.person] if hand.person is not None else -1), arm


class Pipeline:
    """Frames to pointing rays, targets and episode events (see the module docstring).

    Args:
        config: a :class:`PipelineConfig` (or None for the defaults).
        detector, classifier: objects to use instead of building them from the config.
        scene: the :class:`deixis.targets.Scene` rays are resolved against (None: no targets).
        profiles: calibration profiles by user or person id.

    The pipeline reads no files: a configuration that names a scene or calibration file is built
    with :func:`deixis.pipeline.pipeline_from_config`, which reads them.

    Raises:
        InputError: ``config`` names a scene or calibration file and no object was given for it.
    """

    def __init__(self, config: PipelineConfig | None = None, *, detector: Detector | None = None,
                 classifier: GestureFn | None = None, scene: Scene | None = None,
                 profiles: Mapping[str, CalibrationProfile] | None = None) -> None:
        self.config = config or PipelineConfig()
        for key, given in (("scene", scene), ("calibration", profiles)):
            path = getattr(self.config, key)
            if path and given is None:
                raise InputError(f"Pipeline takes the {key} as an object, and the config names the file {path}: "
                                 f"build it with deixis.pipeline.pipeline_from_config(config), which reads it")
        self._detector = detector
        self._classifier = classifier
        self.scene = scene
        self.profiles = profiles
        self.persons = PersonTracker(gate_m=0.8)
        self.decider = ArmDecider()
        self.episode_stage = EpisodeStage(self.config, self._resolve)
        self.frames_seen = 0
        #: source items taken by :meth:`run` (frames, dropped or not)
        self.items_read = 0
        self.frames_dropped = 0
        #: the timestamp (s) and source index of the last frame processed
        self.last_timestamp_s = 0.0
        self.last_index = 0
        #: seconds without a good frame after which heartbeats report the source as stalled
        self.stall_s = 1.0
        #: monotonic clock (s) of the last readable frame :meth:`run` took
        self.last_good_monotonic_s = time.monotonic()

    # ----------------------------------------------------------------------------------------
    @property
    def detector(self) -> Detector | None:
        if self._detector is None and self.config.detector != "truth":
            from deixis.perception import get_detector

            opts = dict(self.config.detector_options)
            if self.config.detector == "mediapipe":
                opts.setdefault("pose", self.config.needs_pose)
                opts.setdefault("static_image_mode", False)
                opts.setdefault("concurrent", self.config.needs_pose)
            self._detector = get_detector(self.config.detector, **opts)
        return self._detector

    @property
    def classifier(self) -> GestureFn | None:
        if self._classifier is None and self.config.gesture != "truth":
            from deixis.perception import get_gesture_classifier

            kw: dict[str, Any] = {}
            if self.config.gesture_model:
                kw["model_path" if self.config.gesture == "cnn" else "path"] = self.config.gesture_model
            self._classifier = get_gesture_classifier(self.config.gesture, **kw)
        return self._classifier

    def close(self) -> None:
        if self._detector is not None and hasattr(self._detector, "close"):
            self._detector.close()

    def __enter__(self) -> Pipeline:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # ----------------------------------------------------------------------------------------
    @property
    def episodes(self) -> dict[tuple[int, str], EpisodeTracker]:
        """The live episode trackers, per (person, arm)."""
        return self.episode_stage.trackers

    def _resolve(self, ray: Ray, person: int) -> Resolved | None:
        if self.scene is None:
            return None
        prof = self.profiles.get(str(person)) if self.profiles else None
        return resolve(self.scene, ray, prof)

    # ----------------------------------------------------------------------------------------
    def process(self, frame: RGBDFrame, *, index: int | None = None, detections: Detections | None = None,
                gestures: Sequence[GestureResult] | None = None, detect_ms: float | None = None) -> FrameResult:
        """Run every stage on one frame; track, arm and episode state carry over between calls.
        ``detect_ms``: the given ``detections`` came from this pipeline's detector (run ahead by
        :meth:`run`) in this time, counted in the frame's ``detect`` and ``total`` timing."""
        idx = self.frames_seen if index is None else index
        self.frames_seen += 1
        t = frame.timestamp
        self.last_timestamp_s, self.last_index = t, idx
        timing: dict[str, float] = {}
        t0 = time.perf_counter() - (detect_ms or 0.0) / 1e3
        det, gestures = self._detect(frame, detections, gestures, timing)
        timing["detect"] += detect_ms or 0.0
        t2 = time.perf_counter()
        ids, skeletons = self._lift(frame, det)
        arms = self._arms(frame, det, gestures, ids, skeletons)
        t3 = time.perf_counter()
        timing["lift"] = (t3 - t2) * 1e3
        hand_rays, finger_rays, hand_reports = self._hand_directions(frame, det, gestures, ids, arms)
        t4 = time.perf_counter()
        timing["direction"] = (t4 - t3) * 1e3
        rays, primary = self._rays(frame, skeletons, arms, hand_rays, finger_rays)
        t5 = time.perf_counter()
        timing["resolve"] = (t5 - t4) * 1e3
        events = self.episode_stage.update(t, idx, primary)
        if self.config.heartbeat_every and idx % self.config.heartbeat_every == 0:
            events.append(Event("heartbeat", t, idx, Heartbeat(
                self.frames_seen, self.frames_dropped, people=len(det.people), hands=len(det.hands),
                pointing=len(primary), episodes_open=self.episode_stage.open_count)))
        timing["episodes"] = (time.perf_counter() - t5) * 1e3
        timing["total"] = (time.perf_counter() - t0) * 1e3
        return FrameResult(idx, t, frame, tuple(hand_reports), det.people, skeletons, tuple(rays), tuple(events),
                           timing, arms=tuple(arms), person_ids=tuple(ids))

    # stages ----------------------------------------------------------------------------------
    def _detect(self, frame: RGBDFrame, detections: Detections | None, gestures: Sequence[GestureResult] | None,
                timing: dict[str, float]) -> tuple[Detections, list[GestureResult]]:
        """detect -> associate hands with people -> classify every hand's gesture."""
        from deixis.perception import associate

        t0 = time.perf_counter()
        if detections is None:
            if self.detector is None:
                raise InputError("detector 'truth' needs a source that provides detections")
            detections = self.detector.detect(frame.color)
        det = associate(detections)
        t1 = time.perf_counter()
        timing["detect"] = (t1 - t0) * 1e3
        if gestures is None:
            if self.classifier is None:
                raise InputError("gesture 'truth' needs a source that provides gestures")
            gestures = [self.classifier(frame.color, h) for h in det.hands]
        timing["classify"] = (time.perf_counter() - t1) * 1e3
        return det, list(gestures)

    def _lift(self, frame: RGBDFrame, det: Detections) -> tuple[list[int], dict[int, Skeleton3D]]:
        """Track ids for people and their 3D skeletons (when pose is used)."""
        from deixis.lift import lift_keypoints, person_anchor

        cam, depth_z = frame.camera, frame.depth_z
        lifted = [lift_keypoints({k: v for k, v in p.keypoints_px.items() if k in LIFTED_JOINTS}, depth_z, cam,
                                 visibility=p.visibility or None, mask=p.mask)
                  if self.config.needs_pose and p.keypoints_px else None for p in det.people]
        centres = [person_anchor(p.keypoints_px, p.box, depth_z, cam, k, skeleton=s)
                   for k, (p, s) in enumerate(zip(det.people, lifted, strict=True))]
        ids = self.persons.update(frame.timestamp, centres)
        skeletons = {pid: s for pid, s in zip(ids, lifted, strict=True) if s is not None}
        return ids, skeletons

    def _arms(self, frame: RGBDFrame, det: Detections, gestures: list[GestureResult], ids: list[int],
              skeletons: dict[int, Skeleton3D]) -> list[ArmState]:
        """Is each arm pointing? 3D kinematics with the hand's gesture as evidence; for a hand
        with no pose (or ``arm_decision: gesture``), its gesture alone."""
        gesture_by_arm: dict[tuple[int, str], float] = {}
        for h, g in zip(det.hands, gestures, strict=True):
            if h.person is not None and h.handedness in ("left", "right"):
                gesture_by_arm[(ids[h.person], h.handedness)] = float(g.score)
        arms: list[ArmState] = []
        if self.config.arm_decision == "kinematics":
            for pid, sk in skeletons.items():
                j = sk.joints_cam
                sh = [j[k] for k in ("left_shoulder", "right_shoulder") if k in j]
                toward = -np.mean(sh, axis=0) / max(float(np.linalg.norm(np.mean(sh, axis=0))), 1e-9) if sh else None
                feats = {arm: arm_features(j, arm, image_down=_IMAGE_DOWN, toward_camera=toward)
                         for arm in ("left", "right")}
                arms += self.decider.update_person(pid, feats, {a: gesture_by_arm.get((pid, a)) for a in feats})
            self.decider.tick()
        decided = {(a.person, a.arm) for a in arms if a.features is not None}
        for h, g in zip(det.hands, gestures, strict=True):
            pid, arm = _arm_key(h, ids)
            if (pid, arm) in decided:
                continue
            ok = g.label == "pointing"
            arms.append(ArmState(pid, arm, ok, float(g.score),
                                 f"hand gesture only (no arm pose): {g.label} {g.score:.2f}", None, float(g.score)))
        return arms

    def _hand_directions(self, frame: RGBDFrame, det: Detections, gestures: list[GestureResult], ids: list[int],
                         arms: list[ArmState]) -> tuple[dict[Key, tuple[Ray, HandDirection]], dict[Key, Ray],
                                                        list[HandReport]]:
        """The first system's 3D hand direction and the index finger's ray (world frame) for the
        hand of every pointing arm, and a report of every hand."""
        from deixis.pointing import HandReport, hand_direction

        cfg = self.config
        want = "hand_geometry" in cfg.ray_models or "fused" in cfg.ray_models
        want_finger = "index_finger" in cfg.ray_models
        pointing = {(a.person, a.arm) for a in arms if a.pointing}
        cam = frame.camera
        hand_rays: dict[Key, tuple[Ray, HandDirection]] = {}
        finger_rays: dict[Key, Ray] = {}
        reports = []
        for h, g in zip(det.hands, gestures, strict=True):
            pid, arm = _arm_key(h, ids)
            hd = None
            if want_finger and (pid, arm) in pointing:
                fr = index_finger_ray(h.landmarks_px, h.landmarks_world, frame.depth_z, cam.intrinsics)
                if fr is not None:
                    finger_rays[(pid, arm)] = Ray(transform_points(fr.origin_cam, cam.cam2world),
                                                  transform_directions(fr.direction_cam, cam.cam2world),
                                                  "index_finger", arm, math.radians(fr.sigma_deg))
            if want and (pid, arm) in pointing:
                person = det.people[h.person] if h.person is not None else None
                try:
                    hd = hand_direction(frame, h, person, method=cfg.method)
                except (DeixisError, ValueError) as exc:
                    log.debug("hand estimate failed: %s", exc)
                e = hd.estimate if hd is not None else None
                if hd is not None and e is not None and e.ok and e.direction is not None and e.origin is not None:
                    r = hand_ray(e.direction, e.tip if e.tip is not None else e.origin, cam.cam2world, arm,
                                 e.bound_deg, sigma_deg=e.sigma_deg)
                    hand_rays[(pid, arm)] = (r, hd)
            reports.append(HandReport(h, g, hd))
        return hand_rays, finger_rays, reports

    def _rays(self, frame: RGBDFrame, skeletons: dict[int, Skeleton3D], arms: list[ArmState],
              hand_rays: dict[Key, tuple[Ray, HandDirection]],
              finger_rays: dict[Key, Ray]) -> tuple[list[PointingRay], dict[Key, Ray]]:
        """Every requested ray model for every pointing arm, resolved against the scene."""
        cfg = self.config
        cam = frame.camera
        cam_pos = cam.cam2world[:3, 3]

        def jsig(p: np.ndarray) -> float:
            return joint_sigma_m(float(np.linalg.norm(p - cam_pos)), focal_px=cam.intrinsics.fx)

        w2c = np.linalg.inv(cam.cam2world)
        rays: list[PointingRay] = []
        primary: dict[tuple[int, str], Ray] = {}
        for key in sorted({(a.person, a.arm) for a in arms if a.pointing}, key=str):
            pid, arm = key
            per_model = assemble_rays(skeletons.get(pid), arm, hand_rays[key][0] if key in hand_rays else None,
                                      cfg.ray_models, jsig, finger=finger_rays.get(key))
            hbox = hand_rays[key][1].hand_box.xyxy if key in hand_rays else None
            for m, r in per_model.items():
                if m not in cfg.ray_models:
                    continue
                res = self._resolve(r, pid)
                rays.append(PointingRay(pid, arm, m, r.origin, r.direction, r.sigma_rad,
                                        res.hit if res else None, res.plane if res else None,
                                        res.target if res else None, res.probabilities if res else {},
                                        hbox, transform_points(r.origin, w2c), w2c[:3, :3] @ r.direction))
            best = per_model.get(cfg.primary) or next((per_model[m] for m in cfg.ray_models if m in per_model), None)
            if best is not None:
                primary[key] = best
        return rays, primary

    def finish(self) -> list[Event]:
        """End open episodes (at the end of a finite source), at the last frame processed: its
        time and its index (not the count of frames seen, which dropped frames make smaller)."""
        return self.episode_stage.finish(self.last_timestamp_s, self.last_index)

    # ----------------------------------------------------------------------------------------
    def run(self, source: Iterable[SourceItem], sinks: Iterable[Sink] = (), *,
            on_result: Callable[[FrameResult], None] | None = None, stop: Callable[[], bool] | None = None) -> Iterator[FrameResult]:
        """Stream a source through the pipeline, writing each result to every sink.

        Unreadable frames are counted (``frames_dropped``) and skipped; a frame that fails inside
        the pipeline is logged and reported as an error result; the run goes on. At the end (or
        when ``stop()`` returns True) open episodes are ended. From a finite source (files, bags,
        lists) each result is passed on one frame later, so the last frame's result also carries
        the events that end the open episodes: one result per frame, none extra. A live source
        (``source.live``) gets every result at once, and its closing events come in one more
        result with no frame (``meta["final"]``). A finite source's next frame is detected in a
        thread while the current one goes on (:mod:`deixis.pipeline.ahead`; the same results).
        """
        return stream(self, source, sinks, on_result=on_result, stop=stop)
