"""Spatial referencing over time: 3D skeleton frames -> pointing episodes -> rays -> targets.

Per frame and person, each arm is tested by the elbow angle (eq. 4-6); pointing frames of an
arm form an episode (a few dropped frames tolerated); when an episode ends its ray is the
thesis' stabilised estimate (middle half of the frames) of the chosen ray model; the ray meets
the scene (first plane hit, nearest target, probabilities). A per-user calibration profile
corrects the hit on its plane (or the direction, for point targets). Person ids come from the
input (``id``) or from a position tracker.

Example:
    >>> eps = reference_episodes(read_skeleton_jsonl("k.jsonl"), load_scene("s.yaml"))  # doctest: +SKIP
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

import numpy as np

from deixis.calibration import CalibrationProfile, fit_direction_offset, fit_plane_calibration
from deixis.direction.skeleton import Ray, arm_is_pointing, skeleton_ray
from deixis.errors import InputError
from deixis.io.skeletons import SkeletonFrame
from deixis.referencing.core import episode_ray, resolve
from deixis.targets import Scene, intersect_plane
from deixis.temporal import Episode, EpisodeTracker, FrameNote, PersonId, PersonTracker

__all__ = ["EpisodeResult", "calibrate_from_episodes", "reference_episodes"]


@dataclass(frozen=True, eq=False)
class EpisodeResult:
    """One finished pointing episode and what it referred to."""

    person: PersonId
    user: str | None
    arm: str
    ray_model: str
    t_start: float
    t_end: float
    origin: np.ndarray
    direction: np.ndarray
    hit: np.ndarray | None
    plane: str | None
    target: str | None
    probabilities: dict[str, float]
    true_target: str | None = None
    deviation_m: float | None = None
    calibrated: bool = False
    frames: int = 0


def _finish(ep: Episode, scene: Scene, model: str, profiles: dict[str, CalibrationProfile] | None) -> EpisodeResult:
    users = [x.get("user") for x in ep.extra if x.get("user") is not None]
    user = Counter(users).most_common(1)[0][0] if users else None
    truths = [x.get("target") for x in ep.extra if x.get("target") is not None]
    true_t = Counter(truths).most_common(1)[0][0] if truths else None
    prof = None
    if profiles:
        prof = profiles.get(str(user)) if user is not None else None
        prof = prof or profiles.get(str(ep.person))
    ray = episode_ray(ep, model)
    res = resolve(scene, ray, prof)
    dev = None
    if true_t is not None and res.hit is not None:
        dev = float(np.linalg.norm(res.hit - scene.target(true_t).center))
    d = res.direction if res.direction is not None else ray.direction
    return EpisodeResult(ep.person, user, ep.arm, model, ep.t_start, ep.t_end, ray.origin, d, res.hit, res.plane,
                         res.target, res.probabilities, true_t, dev, res.calibrated, len(ep.t))


def reference_episodes(frames: Iterable[SkeletonFrame], scene: Scene, *, ray_model: str = "shoulder_wrist",
                       profiles: dict[str, CalibrationProfile] | None = None,
                       max_elbow_angle_deg: float = 30.0, min_frames: int = 3, max_gap: int = 3,
                       joint_sigma_m: float = 0.03) -> list[EpisodeResult]:
    """Run the chain over skeleton frames; returns finished episodes in the order they end."""
    if ray_model in ("hand_geometry", "fused"):
        raise InputError(f"ray model {ray_model!r} needs depth images of the hand; 3D skeletons alone "
                         f"support shoulder_wrist, elbow_wrist, head_wrist, eye_fingertip, wrist_fingertip")
    trackers: dict[tuple[Any, str], EpisodeTracker] = {}
    ptrack = PersonTracker()
    out: list[EpisodeResult] = []
    t_last = 0.0
    for fr in frames:
        t_last = fr.t
        need_ids = any(p.id is None for p in fr.people)
        ids = ptrack.update(fr.t, [p.joints.get("neck", p.joints.get("nose", next(iter(p.joints.values()), np.zeros(3))))
                                   for p in fr.people]) if need_ids else [p.id for p in fr.people]
        seen = set()
        for pid, person in zip(ids, fr.people, strict=True):
            for arm in ("left", "right"):
                key = (pid, arm)
                seen.add(key)
                tr = trackers.setdefault(key, EpisodeTracker(pid, arm, max_gap=max_gap, min_frames=min_frames))
                pointing, _ = arm_is_pointing(person.joints, arm, max_elbow_angle_deg=max_elbow_angle_deg)
                ray: Ray | None = skeleton_ray(person.joints, ray_model, arm, joint_sigma=joint_sigma_m) if pointing else None
                extra = FrameNote(user=person.user, target=person.target,
                                  sigma=None if ray is None else ray.sigma_rad)
                for ev in tr.update(fr.t, None if ray is None else ray.direction,
                                    None if ray is None else ray.origin, extra):
                    if ev.kind == "ended":
                        out.append(_finish(ev.episode, scene, ray_model, profiles))
        for key, tr in trackers.items():
            if key not in seen:
                for ev in tr.update(fr.t, None):
                    if ev.kind == "ended":
                        out.append(_finish(ev.episode, scene, ray_model, profiles))
    for tr in trackers.values():
        for ev in tr.flush(t_last):
            out.append(_finish(ev.episode, scene, ray_model, profiles))
    out.sort(key=lambda e: e.t_end)
    return out


def calibrate_from_episodes(episodes: list[EpisodeResult], scene: Scene, model: str = "per_axis") -> dict[str, CalibrationProfile]:
    """Per-user profiles from episodes whose true target is known (a calibration session)."""
    groups: dict[str, dict[str, dict[str, list[np.ndarray]]]] = {}
    dirs: dict[str, tuple[list[np.ndarray], list[np.ndarray]]] = {}
    for e in episodes:
        if e.true_target is None:
            continue
        user = str(e.user if e.user is not None else e.person)
        tgt = scene.target(e.true_target)
        if tgt.plane is not None:
            # the calibration task names its plane: intersect the ray with it (as the thesis does)
            h = intersect_plane(e.origin, e.direction, scene.plane(tgt.plane))
            if h.point is not None:
                groups.setdefault(user, {}).setdefault(tgt.plane, {}).setdefault(tgt.id, []).append(h.point)
        if tgt.plane is None:
            dv = tgt.center - e.origin
            dirs.setdefault(user, ([], []))[0].append(e.direction)
            dirs[user][1].append(dv / np.linalg.norm(dv))
    profiles: dict[str, CalibrationProfile] = {}
    for user in set(groups) | set(dirs):
        prof = CalibrationProfile()
        for pname, per_t in groups.get(user, {}).items():
            plane = scene.plane(pname)
            est = np.array([plane.to_plane_coords(np.mean(v, axis=0)) for v in per_t.values()])
            tru = np.array([plane.to_plane_coords(scene.target(t).center) for t in per_t])
            if len(per_t) >= (2 if model == "per_axis" else 3):
                prof.planes[pname] = fit_plane_calibration(est, tru, model)
        if user in dirs:
            prof.direction_offset = fit_direction_offset(np.array(dirs[user][0]), np.array(dirs[user][1]))
        if prof.planes or prof.direction_offset is not None:
            profiles[user] = prof
    if not profiles:
        raise InputError("no calibration could be fitted: episodes need true targets (a 'target' per "
                         "person in the input) on at least 2 targets of a plane, or point targets")
    return profiles
