"""JSON of deixis' records: the one place where records become JSON-ready dicts and are rounded.

Every output uses these functions: the event log (:mod:`deixis.outputs.jsonl`), the per-frame
records (``--frames-out``, :mod:`deixis.outputs.frames`), the ROS 2 bag and Foxglove event
channels, the batch tables and the command line's ``--json``. The records themselves
(:mod:`deixis.pipeline.types`, :mod:`deixis.pointing`, :mod:`deixis.perception.types`,
:mod:`deixis.direction.result`, :mod:`deixis.estimate`, :mod:`deixis.referencing.skeletons`,
:mod:`deixis.recognition`) hold full-precision values and know nothing of JSON.

Rounding: positions (m) and pixels of rays and hits to 5 decimals, unit directions to 6, sigma
to 0.001 degree, probabilities to 5 decimals, times (s) to 6.

Example:
    >>> import json
    >>> lines = [json.dumps(event_to_json(e)) for e in result.events]  # doctest: +SKIP
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from typing import TYPE_CHECKING, Any

import numpy as np

from deixis.pipeline.types import EpisodeRecord, Event, FrameResult, Heartbeat, PointingRay

if TYPE_CHECKING:
    from deixis.direction.result import DirectionEstimate
    from deixis.estimate import HandDirection
    from deixis.perception.gesture import GestureResult
    from deixis.perception.types import HandDetection, PersonDetection
    from deixis.pointing import HandReport
    from deixis.recognition import ArmState
    from deixis.referencing.skeletons import EpisodeResult

__all__ = [
    "arm_to_json", "episode_result_to_json", "episode_to_json", "estimate_to_json", "event_to_json",
    "frame_to_json", "gesture_fields", "hand_detection_to_json", "hand_direction_to_json",
    "hand_report_to_json", "heartbeat_to_json", "person_detection_to_json", "ray_to_json",
]

JsonDict = dict[str, Any]


def _round(values: Iterable[Any] | None, nd: int) -> list[float] | None:
    return None if values is None else [round(float(x), nd) for x in values]


def _finite_round(values: Iterable[Any] | None, nd: int) -> list[float] | None:
    """Rounded, or None when any value is not finite."""
    vals = _round(values, nd)
    return vals if vals is None or all(math.isfinite(v) for v in vals) else None


def _floats(values: Iterable[Any] | None) -> list[float] | None:
    return None if values is None else [float(x) for x in values]


def _probabilities(p: dict[str, float]) -> dict[str, float]:
    return {k: round(v, 5) for k, v in p.items()}


def _sigma_deg(sigma_rad: float) -> float:
    return round(float(np.degrees(sigma_rad)), 3)


# the pipeline ------------------------------------------------------------------------------------
def ray_to_json(ray: PointingRay) -> JsonDict:
    """A :class:`PointingRay` (world frame) with its resolution."""
    return {"person": ray.person, "arm": ray.arm, "ray_model": ray.model,
            "origin": _round(ray.origin, 5), "direction": _round(ray.direction, 6),
            "sigma_deg": _sigma_deg(ray.sigma_rad), "hit": _round(ray.hit, 5),
            "plane": ray.plane, "target": ray.target, "probabilities": _probabilities(ray.probabilities),
            "hand_box": list(ray.hand_box) if ray.hand_box else None}


def episode_to_json(rec: EpisodeRecord) -> JsonDict:
    """An :class:`EpisodeRecord` (``t_end`` only once the episode has ended)."""
    out: JsonDict = {
        "episode": rec.episode, "person": rec.person, "arm": rec.arm, "ray_model": rec.ray_model,
        "t_start": round(rec.t_start, 6), "origin": _round(rec.origin, 5), "direction": _round(rec.direction, 6),
        "sigma_deg": _sigma_deg(rec.sigma_rad), "hit": _round(rec.hit, 5), "plane": rec.plane,
        "target": rec.target, "probabilities": _probabilities(rec.probabilities), "frames": rec.frames}
    if rec.t_end is not None:
        out["t_end"] = round(rec.t_end, 6)
    return out


def heartbeat_to_json(hb: Heartbeat) -> JsonDict:
    """A :class:`Heartbeat`: a processed frame's counts, or a dropped frame's stall and error."""
    if hb.dropped:
        return {"frames_seen": hb.frames_seen, "frames_dropped": hb.frames_dropped, "stalled": hb.stalled,
                "error": hb.error}
    return {"people": hb.people, "hands": hb.hands, "pointing": hb.pointing, "episodes_open": hb.episodes_open,
            "frames_seen": hb.frames_seen, "frames_dropped": hb.frames_dropped}


def event_to_json(event: Event) -> JsonDict:
    """An :class:`Event`: ``event`` (its kind), ``t``, ``frame`` and its data's fields."""
    data = event.data
    body = episode_to_json(data) if isinstance(data, EpisodeRecord) else heartbeat_to_json(data)
    return {"event": event.kind, "t": round(event.t, 6), "frame": event.frame_index, **body}


def arm_to_json(arm: ArmState) -> JsonDict:
    """An arm decision (:class:`deixis.recognition.ArmState`) with its kinematic features."""
    f = arm.features
    return {"person": arm.person, "arm": arm.arm, "pointing": arm.pointing,
            "score": round(arm.score, 3), "why": arm.why,
            "elbow_angle_deg": None if f is None else round(f.elbow_angle_deg, 1),
            "bend_deg": None if f is None else round(f.bend_deg, 1),
            "lift_deg": None if f is None else round(f.lift_deg, 1),
            "extension": None if f is None else round(f.extension, 3),
            "gesture_score": None if arm.gesture_score is None else round(arm.gesture_score, 3)}


def frame_to_json(res: FrameResult) -> JsonDict:
    """One :class:`FrameResult` (the ``--frames-out`` line, see :mod:`deixis.outputs.frames`)."""
    ids = list(res.person_ids) or list(range(len(res.people)))
    people = [{"id": ids[k] if k < len(ids) else k, "box": list(p.box.xyxy), "score": round(float(p.score), 3)}
              for k, p in enumerate(res.people)]
    hands = []
    for hr in res.hands:
        h = hr.detection
        person = ids[h.person] if h.person is not None and h.person < len(ids) else None
        hands.append({"box": list(h.box.xyxy), "handedness": h.handedness, "gesture": hr.gesture.label,
                      "gesture_score": round(float(hr.gesture.score), 4), "person": person})
    rays = [{**ray_to_json(r), "origin_cam": _finite_round(r.origin_cam, 5),
             "direction_cam": _finite_round(r.direction_cam, 6)} for r in res.rays]
    return {"frame": res.index, "t": round(float(res.timestamp), 6), "error": res.error, "people": people,
            "hands": hands, "arms": [arm_to_json(a) for a in res.arms], "rays": rays,
            "timing_ms": {k: round(float(v), 3) for k, v in res.timing_ms.items()}}


# detections and hand directions --------------------------------------------------------------------
def hand_detection_to_json(hand: HandDetection) -> JsonDict:
    """A detected hand (pixels)."""
    return {"box": list(hand.box.xyxy), "score": float(hand.score), "handedness": hand.handedness,
            "landmarks_px": None if hand.landmarks_px is None else np.round(hand.landmarks_px, 2).tolist(),
            "person": hand.person}


def person_detection_to_json(person: PersonDetection) -> JsonDict:
    """A detected person (pixels): box, score, keypoints and their visibility."""
    return {"box": list(person.box.xyxy), "score": float(person.score),
            "keypoints_px": {k: [round(float(v[0]), 2), round(float(v[1]), 2)] for k, v in person.keypoints_px.items()},
            "visibility": {k: round(float(v), 3) for k, v in person.visibility.items()}}


def gesture_fields(gesture: GestureResult) -> JsonDict:
    """``gesture`` (label) and ``gesture_score`` (P(pointing)) of a hand."""
    return {"gesture": gesture.label, "gesture_score": round(gesture.score, 4)}


def hand_report_to_json(report: HandReport) -> JsonDict:
    """A hand of :func:`deixis.pointing.find_pointing_hands`: detection, gesture and, when it
    points, its ``estimate`` (:func:`hand_direction_to_json`)."""
    out = {**hand_detection_to_json(report.detection), **gesture_fields(report.gesture)}
    if report.direction is not None:
        out["estimate"] = hand_direction_to_json(report.direction)
    return out


def estimate_to_json(est: DirectionEstimate) -> JsonDict:
    """A :class:`deixis.direction.result.DirectionEstimate` (the ``deixis estimate --json`` fields)."""
    return {
        "status": est.status, "reason": est.reason, "direction": _floats(est.direction),
        "origin": _floats(est.origin), "tip": _floats(est.tip), "sign_resolved": est.sign_resolved,
        "sign_source": est.sign_source, "bound_deg": est.bound_deg, "bound_seed_deg": est.bound_seed_deg,
        "bound_informative": est.bound_informative, "sigma_star_m": est.sigma_star_m,
        "points": est.points_used, "segment_points": est.n_points, "eigenvalues": _floats(est.eigenvalues),
        "method": est.method, "time_ms": est.time_ms, "notes": list(est.notes), "sigma_deg": est.sigma_deg,
        "uncertain": est.uncertain, "uncertain_reasons": list(est.uncertain_reasons),
        "angle_to_los_deg": est.angle_to_los_deg,
    }


def hand_direction_to_json(hd: HandDirection) -> JsonDict:
    """A :class:`deixis.estimate.HandDirection`: the estimate's fields, the hand box, the human
    reference and the per-stage times (a failed segmentation says so in ``reason``)."""
    out = estimate_to_json(hd.estimate)
    if not hd.segment.ok and out["status"] == "failed":
        out["reason"] = f"segmentation: {hd.segment.reason}"
    out["hand_box"] = list(hd.hand_box.xyxy)
    out["human_center"] = None if hd.human_center is None else hd.human_center.tolist()
    out["time_ms"] = hd.timing_ms.get("total", out["time_ms"])
    out["timing_ms"] = dict(hd.timing_ms)
    return out


# the skeleton-file chain ---------------------------------------------------------------------------
def episode_result_to_json(ep: EpisodeResult) -> JsonDict:
    """An episode of :func:`deixis.referencing.reference_episodes` (``deixis targets`` lines);
    ``user`` and ``true_target`` / ``deviation_m`` only when known."""
    out: JsonDict = {
        "person": ep.person, "t_start": ep.t_start, "t_end": ep.t_end, "arm": ep.arm,
        "ray_model": ep.ray_model, "origin": _round(ep.origin, 5), "direction": _round(ep.direction, 6),
        "hit": _round(ep.hit, 5), "plane": ep.plane, "target": ep.target,
        "probabilities": _probabilities(ep.probabilities), "frames": ep.frames, "calibrated": ep.calibrated,
    }
    if ep.user is not None:
        out["user"] = ep.user
    if ep.true_target is not None:
        out["true_target"] = ep.true_target
        out["deviation_m"] = ep.deviation_m
    return out
