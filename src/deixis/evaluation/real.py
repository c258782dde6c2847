"""Evaluation on real recordings labelled by hand: pointing decisions per person and frame, and
rays against manual 3D arm and finger rays.

Labels are JSON files (``labels_*.json`` in one folder, merged), one entry per frame and person::

    {"frames": {"00020": {"people": [
        {"person": "seated", "box": [x0, y0, x1, y1], "pointing": true, "ambiguous": false,
         "arm": "right", "hand_form": "one_finger", "finger_visible": true,
         "keypoints_px": {"right": {"shoulder": [x, y], "elbow": [x, y], "wrist": [x, y],
                                    "index_mcp": [x, y], "index_tip": [x, y]}}}, ...]}}}

**Manual 3D rays**, the way the first seed's authors labelled theirs with a point-cloud viewer:
the labelled shoulder, elbow and wrist are lifted with the real depth down the arm's chain
(:func:`deixis.lift.lift_keypoints`: a patch's depth clusters, the nearest within reach of the
parent joint, so background seen past a thin forearm is rejected); the arm ray is shoulder ->
wrist. The finger ray runs from the labelled index MCP to the labelled tip (their pixels fix its
image direction); its depth slope is a robust line fit of depth against position along the
finger over the pixels of the segment (3 px wide, the first 80%: at the tip the sensor mixes
finger and wall) that lie within 6 cm of the MCP's depth.

Example:
    >>> labels = load_labels("benchmarks/labels/realsense-two-people-pointing")  # doctest: +SKIP
    >>> labels["00030"][0].pointing  # doctest: +SKIP
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from deixis.camera import Camera, backproject
from deixis.errors import InputError
from deixis.frame import Box
from deixis.lift import depth_candidates, lift_keypoints

__all__ = ["PersonLabel", "angle_deg", "finger_line", "load_labels", "manual_rays", "match_people"]


@dataclass(frozen=True)
class PersonLabel:
    """One person in one labelled frame."""

    frame: str
    person: str
    box: Box
    pointing: bool
    ambiguous: bool
    arms: tuple[str, ...]  # the pointing arms ("left"/"right")
    hand_form: str | None
    finger_visible: bool
    keypoints_px: dict[str, dict[str, tuple[float, float]]] = field(default_factory=dict)


def _pt(v: Any) -> tuple[float, float] | None:
    if v is None:
        return None
    return (float(v[0]), float(v[1]))


def load_labels(folder: str | Path) -> dict[str, list[PersonLabel]]:
    """All ``labels_*.json`` files of a folder, merged: frame name -> people."""
    root = Path(folder)
    files = sorted(root.glob("labels_*.json"))
    if not files:
        raise InputError(f"{root}: no labels_*.json files")
    out: dict[str, list[PersonLabel]] = {}
    for f in files:
        try:
            data = json.loads(f.read_text(encoding="utf-8"))
            for name, fr in data["frames"].items():
                people = []
                for p in fr["people"]:
                    arm = p.get("arm")
                    arms = ("left", "right") if arm == "both" else ((arm,) if arm in ("left", "right") else ())
                    kp = {a: {k: q for k, v in pts.items() if (q := _pt(v)) is not None}
                          for a, pts in (p.get("keypoints_px") or {}).items()}
                    people.append(PersonLabel(name, p["person"], Box.from_xyxy(p["box"]), bool(p["pointing"]),
                                              bool(p.get("ambiguous", False)), arms, p.get("hand_form"),
                                              bool(p.get("finger_visible", True)), kp))
                out[name] = people
        except (KeyError, TypeError, ValueError) as exc:
            raise InputError(f"{f}: not a labels file ({exc})") from exc
    return out


def angle_deg(a: np.ndarray, b: np.ndarray) -> float:
    """Angle between two directions (degrees)."""
    na, nb = float(np.linalg.norm(a)), float(np.linalg.norm(b))
    return math.degrees(math.acos(max(-1.0, min(1.0, float(a @ b) / max(na * nb, 1e-12)))))


def finger_line(kp: dict[str, tuple[float, float]], wrist: np.ndarray | None,
                depth_z: np.ndarray) -> tuple[float, np.ndarray, np.ndarray, np.ndarray] | None:
    """A labelled finger's knuckle depth (metres: the nearest depth layer at the index MCP within
    0.2 m of the lifted wrist, camera frame) and its knuckle -> tip line sampled once a pixel:
    ``(z_mcp, ts, us, vs)`` with ``ts`` from 0 (knuckle) to 1 (tip). None when the knuckle has
    no depth near the wrist."""
    (u0, v0), (u1, v1) = kp["index_mcp"], kp["index_tip"]
    cands = depth_candidates(depth_z, u0, v0, radius=3)
    if wrist is not None:
        cands = [z for z in cands if abs(z - wrist[2]) < 0.2]
    if not cands:
        return None
    n = max(int(math.hypot(u1 - u0, v1 - v0)), 2)
    ts = np.linspace(0.0, 1.0, n + 1)
    return float(cands[0]), ts, u0 + ts * (u1 - u0), v0 + ts * (v1 - v0)


def _finger_ray(kp: dict[str, tuple[float, float]], wrist: np.ndarray | None, depth_z: np.ndarray,
                cam: Camera) -> tuple[np.ndarray, np.ndarray] | None:
    if "index_mcp" not in kp or "index_tip" not in kp:
        return None
    intr = cam.intrinsics
    (u0, v0), (u1, v1) = kp["index_mcp"], kp["index_tip"]
    line = finger_line(kp, wrist, depth_z)
    if line is None:
        return None
    z_mcp, ts, us, vs = line
    h, w = depth_z.shape
    t_all, z_all = [], []
    for du in (-1, 0, 1):
        for dv in (-1, 0, 1):
            iu = np.clip(np.round(us + du).astype(int), 0, w - 1)
            iv = np.clip(np.round(vs + dv).astype(int), 0, h - 1)
            z = depth_z[iv, iu].astype(np.float64)
            keep = (z > 0) & (np.abs(z - z_mcp) < 0.06) & (ts <= 0.8)  # the tip's pixels mix with the wall
            t_all.append(ts[keep])
            z_all.append(z[keep])
    t, z = np.concatenate(t_all), np.concatenate(z_all)
    slope = 0.0
    if t.size >= 6 and np.ptp(t) > 0.3:
        for _ in range(2):  # least squares, then once more without the points beyond 2.5 MAD
            slope, icpt = np.polyfit(t, z, 1)
            r = z - (icpt + slope * t)
            mad = float(np.median(np.abs(r - np.median(r)))) * 1.4826 + 1e-3
            ok = np.abs(r) <= 2.5 * mad
            if ok.sum() < 6:
                break
            t, z = t[ok], z[ok]
        z0 = float(icpt)
    else:
        z0 = z_mcp
    z1 = z0 + float(slope)
    p0 = backproject(np.array([u0, v0]), z0, intr)
    p1 = backproject(np.array([u1, v1]), z1, intr)
    d = p1 - p0
    if float(np.linalg.norm(d)) < 0.01:
        return None
    return p0, d / np.linalg.norm(d)


def manual_rays(label: PersonLabel, depth_z: np.ndarray, cam: Camera) -> dict[str, dict[str, Any]]:
    """Per pointing arm: ``arm`` (shoulder -> wrist) and ``finger`` (MCP -> tip) rays, each
    ``(origin, unit direction)`` in the camera frame or None, and the lifted joints."""
    out: dict[str, dict[str, Any]] = {}
    for arm in label.arms:
        kp = label.keypoints_px.get(arm, {})
        names = {f"{arm}_{k}": np.array(v) for k, v in kp.items() if k in ("shoulder", "elbow", "wrist")}
        sk = lift_keypoints(names, depth_z, cam)
        j = sk.joints_cam
        s, wr = j.get(f"{arm}_shoulder"), j.get(f"{arm}_wrist")
        arm_ray = None
        if s is not None and wr is not None and float(np.linalg.norm(wr - s)) > 0.05:
            arm_ray = (s, (wr - s) / np.linalg.norm(wr - s))
        finger = _finger_ray(kp, wr, depth_z, cam) if label.finger_visible else None
        out[arm] = {"arm": arm_ray, "finger": finger, "joints": j}
    return out


def match_people(labels: list[PersonLabel], boxes: list[Box], min_iou: float = 0.3) -> dict[int, int]:
    """Labelled person index -> detected person index, greedily by box IoU (at least ``min_iou``)."""
    pairs = sorted(((lab.box.iou(b), i, k) for i, lab in enumerate(labels) for k, b in enumerate(boxes)),
                   reverse=True)
    out: dict[int, int] = {}
    used: set[int] = set()
    for iou, i, k in pairs:
        if iou < min_iou or i in out or k in used:
            continue
        out[i] = k
        used.add(k)
    return out
