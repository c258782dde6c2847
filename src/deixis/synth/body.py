"""A kinematic person with anatomically plausible dimensions, built from analytic shapes.

Everything here is in the *world* frame (REP 103: x forward, y left, z up, metres). A person
stands on the floor (z = 0) at ``position`` facing ``yaw``. Each arm either hangs relaxed or
points: a pointing arm is given the finger direction and bends at elbow and wrist as people do
(arm extended or bent, the finger not parallel to the forearm). Hands come in the seed's two
ubiquitous pointing forms: ``"one_finger"`` (fist with the index finger out, possibly slightly
bent) and ``"flat"`` (fingers extended together, thumb flexed).

Dimensions (adult, scale 1.0): shoulder height 1.45 m, shoulder width 0.38 m, upper arm 0.30 m,
forearm 0.27 m, wrist to knuckles 0.09 m, index finger 0.094 m (phalanges 0.045/0.027/0.022 m,
radii 9.5/8.5/7.5 mm), palm width 0.084 m (after anthropometric tables, e.g. Gordon et al.
1989, ANSUR).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from deixis.synth.kinematics import perpendicular, reachable, rotate, two_link_elbow, unit
from deixis.synth.primitives import Capsule, Ellipsoid, Shape, Sphere

__all__ = [
    "ArmPose",
    "BodyPart",
    "HAND_FORMS",
    "KEYPOINT_NAMES",
    "PersonModel",
    "PointingArm",
    "SLEEVES",
    "THUMBS",
    "build_person",
    "finger_forearm_deg",
    "hand_frame",
    "rotate",
]

HAND_FORMS = ("one_finger", "flat")

#: Keypoints the generator reports (deixis names, see deixis.perception for the mapping).
KEYPOINT_NAMES = (
    "nose", "left_eye", "right_eye", "head", "neck",
    "left_shoulder", "right_shoulder", "left_elbow", "right_elbow", "left_wrist", "right_wrist",
    "left_index_mcp", "right_index_mcp", "left_index_tip", "right_index_tip",
    "left_hip", "right_hip",
)


@dataclass(frozen=True)
class PointingArm:
    """How one arm points.

    Attributes:
        direction: (3,) world-frame unit direction the finger should point along.
        form: ``"one_finger"`` or ``"flat"``.
        elbow_flex_deg: 0 for an extended arm; 30-90 for a bent one (elbow below the line).
        hand_dev_deg: angle between the finger and the hand axis (finger not parallel).
        wrist_dev_deg: angle between the hand axis and the forearm.
        dev_azimuth_rad: around the finger, which way those deviations go.
        finger_bend_deg: total curl of the index finger over its three phalanges.
        roll_deg: rotation of the hand about its axis (0: back of the hand up).
        reach: fraction of full arm length between shoulder and wrist when extended.
        fingertip_target: when given, the arm is posed so the index fingertip lands here
            (world frame) and ``direction`` is only used as the finger's direction.
        wrist_flex_deg: wrist flexion (+, toward the palm) or extension (-) about the hand's
            lateral axis, on top of ``wrist_dev_deg``.
        hand_scale: hand size relative to the body's (0.8-1.2 in the wide randomisation).
        finger_radius_scale: finger thickness relative to the anthropometric radii.
        thumb: ``"tucked"`` (along the curled fingers / across the palm), ``"out"``
            (abducted sideways) or ``"up"`` (raised, as in a "gun" hand).
        sleeve: ``"none"`` (bare forearm), ``"sleeve"`` (a sleeve down to the wrist) or
            ``"cuff"`` (a wide cuff just behind the wrist).
    """

    direction: np.ndarray
    form: str = "one_finger"
    elbow_flex_deg: float = 0.0
    hand_dev_deg: float = 0.0
    wrist_dev_deg: float = 0.0
    dev_azimuth_rad: float = 0.0
    finger_bend_deg: float = 0.0
    roll_deg: float = 0.0
    reach: float = 1.0
    fingertip_target: np.ndarray | None = None
    wrist_flex_deg: float = 0.0
    hand_scale: float = 1.0
    finger_radius_scale: float = 1.0
    thumb: str = "tucked"
    sleeve: str = "none"


THUMBS = ("tucked", "out", "up")
SLEEVES = ("none", "sleeve", "cuff")


@dataclass(frozen=True, eq=False)
class BodyPart:
    """A shape with the part name and the person it belongs to."""

    shape: Shape
    part: str
    person: int
    color: tuple[float, float, float]


@dataclass(frozen=True, eq=False)
class ArmPose:
    shoulder: np.ndarray
    elbow: np.ndarray
    wrist: np.ndarray
    mcp: np.ndarray | None = None
    tip: np.ndarray | None = None
    finger_direction: np.ndarray | None = None
    forearm_direction: np.ndarray | None = None

    def pointing(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(mcp, tip, finger_direction)`` of a pointing arm: (3,) world frame, metres.

        Raises:
            ValueError: the arm hangs relaxed (it has no pointing finger).
        """
        if self.mcp is None or self.tip is None or self.finger_direction is None:
            raise ValueError("ArmPose.pointing: the arm is not pointing (a relaxed arm has no "
                             "index knuckle, fingertip or finger direction)")
        return self.mcp, self.tip, self.finger_direction


@dataclass(eq=False)
class PersonModel:
    """A built person: its shapes (world frame), keypoints and pointing ground truth."""

    person: int
    parts: list[BodyPart]
    keypoints: dict[str, np.ndarray]
    center: np.ndarray
    arms: dict[str, ArmPose] = field(default_factory=dict)
    forms: dict[str, str] = field(default_factory=dict)


SKIN = (0.86, 0.66, 0.55)


def _thumb(wrist: np.ndarray, a: np.ndarray, n: np.ndarray, s: np.ndarray, k: float, kind: str,
           pre: str, person: int, default: tuple[np.ndarray, np.ndarray]) -> BodyPart:
    if kind == "tucked":
        p0, p1 = default
    else:
        p0 = wrist + a * 0.035 * k + s * 0.040 * k
        way = unit(0.55 * a + 0.85 * s) if kind == "out" else unit(0.45 * a + 0.3 * s + 0.85 * n)
        p1 = p0 + way * 0.055 * k
    return BodyPart(Capsule(p0, p1, 0.0105 * k), f"{pre}_thumb", person, SKIN)


def _hand_parts(wrist: np.ndarray, a: np.ndarray, n: np.ndarray, s: np.ndarray, d: np.ndarray,
                form: str, bend_deg: float, scale: float, side: str, person: int,
                radius_scale: float = 1.0, thumb: str = "tucked",
                ) -> tuple[list[BodyPart], np.ndarray, np.ndarray]:
    """Shapes of a pointing hand; returns (parts, index MCP, index tip).

    a: hand axis (wrist to knuckles), n: back-of-hand normal, s: lateral toward the thumb,
    d: finger direction.
    """
    k = scale
    rot = np.stack([a, s, n], axis=1)
    parts: list[BodyPart] = []
    pre = f"{side}_hand"
    if form == "one_finger":
        parts.append(BodyPart(Ellipsoid(wrist + a * 0.055 * k - n * 0.004 * k, rot,
                                        np.array([0.050, 0.044, 0.030]) * k),
                              f"{pre}_palm", person, SKIN))
        knuck = wrist + a * 0.093 * k - n * 0.014 * k
        parts.append(BodyPart(Capsule(knuck - s * 0.030 * k, knuck + s * 0.012 * k, 0.016 * k),
                              f"{pre}_curled", person, SKIN))
        parts.append(_thumb(wrist, a, n, s, k, thumb, pre, person,
                            (wrist + a * 0.035 * k + s * 0.040 * k - n * 0.006 * k,
                             wrist + a * 0.080 * k + s * 0.018 * k - n * 0.024 * k)))
        mcp = wrist + a * 0.090 * k + s * 0.024 * k + n * 0.004 * k
        lengths = np.array([0.045, 0.027, 0.022]) * k
        radii = np.array([0.0095, 0.0085, 0.0075]) * k * radius_scale
        # curl toward the palm; the chord from MCP to tip is kept along d
        bend = np.radians(bend_deg)
        curl_axis = perpendicular(d, n) if abs(d @ n) < 0.99 else s
        angles = np.array([-0.5, 0.0, 0.5]) * bend
        dirs = [rotate(d, curl_axis, float(ang)) for ang in angles]
        chord = sum(L * u for L, u in zip(lengths, dirs, strict=True))
        # rotate all phalanges so that the chord is exactly along d
        fix_axis = np.cross(unit(chord), d)
        fix_ang = float(np.arcsin(np.clip(np.linalg.norm(fix_axis), -1, 1)))
        dirs = [rotate(u, fix_axis, fix_ang) for u in dirs]
        p = mcp.copy()
        for i, (L, u, r) in enumerate(zip(lengths, dirs, radii, strict=True)):
            q = p + L * u
            parts.append(BodyPart(Capsule(p, q, float(r)), f"{pre}_index{i}", person, SKIN))
            p = q
        tip = p + dirs[-1] * radii[-1]
    elif form == "flat":
        parts.append(BodyPart(Ellipsoid(wrist + a * 0.050 * k, rot,
                                        np.array([0.050, 0.042, 0.014]) * k),
                              f"{pre}_palm", person, SKIN))
        parts.append(_thumb(wrist, a, n, s, k, thumb, pre, person,
                            (wrist + a * 0.020 * k + s * 0.036 * k - n * 0.004 * k,
                             wrist + a * 0.070 * k + s * 0.002 * k - n * 0.014 * k)))
        offsets = np.array([0.0265, 0.0088, -0.0088, -0.0260]) * k
        lengths = np.array([0.085, 0.092, 0.087, 0.068]) * k
        base = wrist + a * 0.095 * k
        mcp = base + s * offsets[0]
        tip = mcp
        for i, (off, L) in enumerate(zip(offsets, lengths, strict=True)):
            start = base + s * off
            end = start + d * L
            parts.append(BodyPart(Capsule(start, end, 0.0085 * k * radius_scale), f"{pre}_finger{i}",
                                  person, SKIN))
            if i == 0:
                tip = end + d * 0.0085 * k * radius_scale
    else:
        raise ValueError(f"unknown hand form {form!r}; expected one of {HAND_FORMS}")
    return parts, mcp, tip


def hand_frame(spec: PointingArm, side: str, up: np.ndarray | None = None,
               forward: np.ndarray | None = None) -> tuple[np.ndarray, ...]:
    """The finger direction ``d``, hand axis ``a``, back-of-hand normal ``n``, thumb side ``s``
    and forearm direction of a pointing arm (world frame), from its deviations and roll."""
    up = np.array([0.0, 0.0, 1.0]) if up is None else up
    forward = np.array([1.0, 0.0, 0.0]) if forward is None else forward
    d = unit(spec.direction)
    # the deviations: finger vs hand axis, hand axis vs forearm, around a common azimuth
    perp0 = perpendicular(d, up)
    dev_axis = rotate(perp0, d, spec.dev_azimuth_rad)
    a = rotate(d, dev_axis, np.radians(spec.hand_dev_deg))
    fore = rotate(a, dev_axis, np.radians(spec.wrist_dev_deg))
    # back of the hand: "up" around the hand axis, then rolled
    n0 = unit(up - (up @ a) * a) if abs(a @ up) < 0.98 else perpendicular(a, forward)
    n = rotate(n0, a, np.radians(spec.roll_deg))
    s_dir = unit(np.cross(n, a) * (1.0 if side == "right" else -1.0))  # toward the thumb
    if spec.wrist_flex_deg:
        # flexion bends the hand toward the palm (-n): the forearm turns the other way
        fore = rotate(fore, np.cross(a, n), -np.radians(spec.wrist_flex_deg))
    return d, a, n, s_dir, fore


def finger_forearm_deg(spec: PointingArm, side: str = "right") -> float:
    """Angle between the finger direction and the forearm of a pointing arm, degrees."""
    d, _, _, _, fore = hand_frame(spec, side)
    return float(np.degrees(np.arccos(np.clip(d @ fore, -1.0, 1.0))))


def build_person(person: int, position: np.ndarray, yaw_rad: float,
                 arms: dict[str, PointingArm], *, scale: float = 1.0,
                 shirt: tuple[float, float, float] = (0.25, 0.35, 0.6),
                 trousers: tuple[float, float, float] = (0.2, 0.2, 0.25),
                 rng: np.random.Generator | None = None) -> PersonModel:
    """Build a person's shapes, keypoints and arm poses in the world frame.

    Args:
        person: the person's id.
        position: (2,) or (3,) floor position (x, y) in metres.
        yaw_rad: facing direction (0: along world +x).
        arms: ``{"right": PointingArm(...), "left": ...}`` for the pointing arms; other arms hang.
        scale: body size (1.0 = 1.75 m adult).
    """
    rng = rng or np.random.default_rng(0)
    k = scale
    pos = np.array([position[0], position[1], 0.0], float)
    f = np.array([np.cos(yaw_rad), np.sin(yaw_rad), 0.0])
    left = np.array([-np.sin(yaw_rad), np.cos(yaw_rad), 0.0])
    up = np.array([0.0, 0.0, 1.0])
    kp: dict[str, np.ndarray] = {}
    parts: list[BodyPart] = []
    head = pos + up * 1.64 * k
    kp["head"] = head
    kp["neck"] = pos + up * 1.50 * k
    kp["nose"] = head + f * 0.105 * k - up * 0.01 * k
    kp["left_eye"] = head + f * 0.085 * k + left * 0.032 * k + up * 0.025 * k
    kp["right_eye"] = head + f * 0.085 * k - left * 0.032 * k + up * 0.025 * k
    head_rot = np.stack([f, left, up], axis=1)
    parts.append(BodyPart(Ellipsoid(head, head_rot, np.array([0.10, 0.078, 0.115]) * k),
                          "head", person, SKIN))
    parts.append(BodyPart(Sphere(kp["nose"] - f * 0.012 * k, 0.017 * k), "head", person, SKIN))
    parts.append(BodyPart(Capsule(pos + up * 1.42 * k, pos + up * 1.55 * k, 0.055 * k), "neck",
                          person, SKIN))
    torso_c = pos + up * 1.20 * k
    parts.append(BodyPart(Ellipsoid(torso_c, head_rot, np.array([0.12, 0.20, 0.31]) * k),
                          "torso", person, shirt))
    for side, sgn in (("left", 1.0), ("right", -1.0)):
        hip = pos + up * 0.93 * k + left * sgn * 0.10 * k
        kp[f"{side}_hip"] = hip
        knee = pos + up * 0.50 * k + left * sgn * 0.105 * k + f * 0.01
        foot = pos + up * 0.06 * k + left * sgn * 0.11 * k
        parts.append(BodyPart(Capsule(hip, knee, 0.075 * k), f"{side}_thigh", person, trousers))
        parts.append(BodyPart(Capsule(knee, foot, 0.055 * k), f"{side}_shin", person, trousers))
        parts.append(BodyPart(Capsule(foot, foot + f * 0.16 * k, 0.045 * k), f"{side}_foot",
                              person, (0.1, 0.1, 0.1)))
    arm_poses: dict[str, ArmPose] = {}
    forms: dict[str, str] = {}
    L_up, L_fore = 0.30 * k, 0.27 * k
    for side, sgn in (("left", 1.0), ("right", -1.0)):
        shoulder = pos + up * 1.45 * k + left * sgn * 0.19 * k
        kp[f"{side}_shoulder"] = shoulder
        spec = arms.get(side)
        if spec is None:
            # relaxed arm hanging slightly outward and forward
            out = rng.uniform(0.05, 0.2)
            fwd = rng.uniform(-0.05, 0.25)
            u = unit(-up + left * sgn * out + f * fwd * 0.5)
            elbow = shoulder + u * L_up
            fdir = unit(-up + f * fwd + left * sgn * out * 0.5)
            wrist = elbow + fdir * L_fore
            parts.append(BodyPart(Capsule(shoulder, elbow, 0.042 * k), f"{side}_upper_arm",
                                  person, shirt))
            parts.append(BodyPart(Capsule(elbow, wrist, 0.032 * k), f"{side}_forearm", person, SKIN))
            hand_rot = np.stack([fdir, perpendicular(fdir, f), np.cross(fdir, perpendicular(fdir, f))], 1)
            parts.append(BodyPart(Ellipsoid(wrist + fdir * 0.075 * k, hand_rot,
                                            np.array([0.08, 0.045, 0.02]) * k),
                                  f"{side}_hand_relaxed", person, SKIN))
            kp[f"{side}_elbow"], kp[f"{side}_wrist"] = elbow, wrist
            kp[f"{side}_index_mcp"] = wrist + fdir * 0.09 * k
            kp[f"{side}_index_tip"] = wrist + fdir * 0.17 * k
            arm_poses[side] = ArmPose(shoulder, elbow, wrist)
            continue
        d, a, n, s_dir, fore = hand_frame(spec, side, up, f)
        flex = np.radians(spec.elbow_flex_deg)
        if spec.fingertip_target is not None:
            # place the wrist so the tip lands on the target, elbow solved by two-link IK
            hand_len = 0.19 * k
            wrist = np.asarray(spec.fingertip_target, float) - d * hand_len
            wrist = reachable(shoulder, wrist, L_up + L_fore)
            elbow = two_link_elbow(shoulder, wrist, L_up, L_fore, -up)
            fore = unit(wrist - elbow)
        else:
            if flex > 1e-6:
                bend_axis = perpendicular(fore, -up)
                u_dir = rotate(fore, bend_axis, -flex)
                if u_dir @ up > (fore @ up):  # make sure the elbow drops below the line
                    u_dir = rotate(fore, bend_axis, flex)
            else:
                u_dir = fore
            elbow = shoulder + u_dir * L_up * spec.reach
            wrist = elbow + fore * L_fore * spec.reach
        parts.append(BodyPart(Capsule(shoulder, elbow, 0.042 * k), f"{side}_upper_arm", person, shirt))
        if spec.sleeve == "sleeve":
            parts.append(BodyPart(Capsule(elbow, wrist - fore * 0.005 * k, 0.043 * k), f"{side}_sleeve",
                                  person, shirt))
        else:
            parts.append(BodyPart(Capsule(elbow, wrist, 0.032 * k), f"{side}_forearm", person, SKIN))
            if spec.sleeve == "cuff":
                parts.append(BodyPart(Capsule(wrist - fore * 0.075 * k, wrist - fore * 0.02 * k,
                                              0.045 * k), f"{side}_cuff", person, shirt))
        hand_parts, mcp, tip = _hand_parts(wrist, a, n, s_dir, d, spec.form, spec.finger_bend_deg,
                                           k * spec.hand_scale, side, person,
                                           spec.finger_radius_scale, spec.thumb)
        parts.extend(hand_parts)
        kp[f"{side}_elbow"], kp[f"{side}_wrist"] = elbow, wrist
        kp[f"{side}_index_mcp"], kp[f"{side}_index_tip"] = mcp, tip
        arm_poses[side] = ArmPose(shoulder, elbow, wrist, mcp, tip, unit(tip - mcp), fore)
        forms[side] = spec.form
    return PersonModel(person, parts, kp, torso_c, arm_poses, forms)
