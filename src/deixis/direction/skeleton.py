"""Pointing rays from a 3D skeleton (the second system, section 3.1-3.2), and their fusion with
the hand-geometry direction of the first.

Ray models (each for the ``left`` and the ``right`` arm), origin -> through-point:

- ``shoulder_wrist``: shoulder -> wrist (the thesis' choice);
- ``elbow_wrist``: elbow -> wrist (the forearm);
- ``head_wrist``: head (nose, else the mean of the eyes) -> wrist;
- ``eye_fingertip``: the eye on the pointing side (else the mean of the eyes) -> index
  fingertip, the line people actually align with the target;
- ``wrist_fingertip``: wrist -> index fingertip;
- ``hand_geometry``: the first system's direction, lifted to the world frame (given by the
  caller as a :class:`deixis.direction.DirectionEstimate` in the camera frame);
- ``fused``: hand geometry and a skeleton ray (``shoulder_wrist`` unless told otherwise)
  combined by inverse-variance weighting of their unit vectors, so the hand dominates close to
  the camera (small Davis-Kahan bound) and the skeleton far away.

Each ray carries an angular standard deviation ``sigma_rad``: for joint-pair rays, the joints'
position noise (from the depth noise model at their distance, plus keypoint pixel noise) over
the pair's length, combined with the model's own error (:data:`MODEL_ERROR_DEG`); for the
hand, its Davis-Kahan bound (with a floor for model error).

Pointing recognition (eq. 4-6): the elbow angle ``theta`` between shoulder->elbow and
shoulder->wrist is small for a stretched arm; an arm points when ``theta`` is below
``max_elbow_angle_deg`` and the forearm is raised at least ``min_elevation_deg`` above
hanging straight down.

Example:
    >>> j = {"right_shoulder": np.array([0, -0.2, 1.45]), "right_elbow": np.array([0.3, -0.2, 1.45]),
    ...      "right_wrist": np.array([0.57, -0.2, 1.45])}
    >>> ray = skeleton_ray(j, "shoulder_wrist", "right")
    >>> ray.direction.round(3).tolist(), round(elbow_angle_deg(j, "right"), 1)
    ([1.0, 0.0, 0.0], 0.0)
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np

from deixis.errors import InputError
from deixis.noise import NoiseModel, get_noise_model

__all__ = [
    "MODEL_ERROR_DEG",
    "RAY_MODELS",
    "SKELETON_MODELS",
    "Ray",
    "arm_is_pointing",
    "assemble_rays",
    "elbow_angle_deg",
    "fuse_rays",
    "hand_ray",
    "joint_sigma_m",
    "orient_like",
    "skeleton_ray",
]

ARMS = ("left", "right")


@dataclass(frozen=True, eq=False)
class Ray:
    """A pointing ray in the world frame.

    Attributes:
        origin: (3,) metres; direction: (3,) unit.
        model: the ray model's name; arm: ``left``/``right``.
        sigma_rad: angular standard deviation of the direction.
    """

    origin: np.ndarray
    direction: np.ndarray
    model: str
    arm: str
    sigma_rad: float


def joint_sigma_m(point_cam_or_dist: float, noise: str | NoiseModel = "realsense_d4xx",
                  pixel_sigma: float = 3.0, focal_px: float = 615.0) -> float:
    """Position noise (m) of a joint at a distance: depth noise and keypoint pixel noise."""
    z = max(float(point_cam_or_dist), 0.1)
    axial = float(get_noise_model(noise).sigma(np.array([z]))[0])
    lateral = pixel_sigma * z / focal_px
    return math.hypot(axial, lateral * math.sqrt(2))


def _get(j: Mapping[str, np.ndarray], name: str) -> np.ndarray | None:
    v = j.get(name)
    if v is None:
        return None
    a = np.asarray(v, dtype=np.float64)
    return a if a.shape == (3,) and np.all(np.isfinite(a)) else None


def _head(j: Mapping[str, np.ndarray], arm: str) -> np.ndarray | None:
    for name in ("nose", "head"):
        v = _get(j, name)
        if v is not None:
            return v
    eyes = [e for e in (_get(j, "left_eye"), _get(j, "right_eye")) if e is not None]
    return np.mean(eyes, axis=0) if eyes else None


def _eye(j: Mapping[str, np.ndarray], arm: str) -> np.ndarray | None:
    v = _get(j, f"{arm}_eye")
    if v is not None:
        return v
    eyes = [e for e in (_get(j, "left_eye"), _get(j, "right_eye")) if e is not None]
    return np.mean(eyes, axis=0) if eyes else None


def _tip(j: Mapping[str, np.ndarray], arm: str) -> np.ndarray | None:
    return _get(j, f"{arm}_index_tip") if _get(j, f"{arm}_index_tip") is not None else _get(j, f"{arm}_index")


PairFn = Callable[[Mapping[str, np.ndarray], str], tuple[np.ndarray | None, np.ndarray | None]]

_PAIRS: dict[str, PairFn] = {
    "shoulder_wrist": lambda j, a: (_get(j, f"{a}_shoulder"), _get(j, f"{a}_wrist")),
    "elbow_wrist": lambda j, a: (_get(j, f"{a}_elbow"), _get(j, f"{a}_wrist")),
    "head_wrist": lambda j, a: (_head(j, a), _get(j, f"{a}_wrist")),
    "eye_fingertip": lambda j, a: (_eye(j, a), _tip(j, a)),
    "wrist_fingertip": lambda j, a: (_get(j, f"{a}_wrist"), _tip(j, a)),
}

#: The joint-pair ray models (3D skeletons alone suffice for these).
SKELETON_MODELS: tuple[str, ...] = tuple(_PAIRS)
#: Ray models by name: the skeleton's, ``hand_geometry`` (the first system's depth direction),
#: ``index_finger`` (the detector's 2D index line lifted with depth,
#: :mod:`deixis.direction.landmarks`) and ``fused`` (hand geometry with shoulder->wrist).
RAY_MODELS = (*SKELETON_MODELS, "hand_geometry", "index_finger", "fused")

#: Each joint-pair model's own angular error (deg) when the person aligns eye, fingertip and
#: target: the line it draws is not the one aimed along. Measured as the raw error of each
#: model in the simulated E1/E2 (``deixis experiment``), rounded; added to the joint noise so
#: that fusion weighs the skeleton by its real uncertainty.
MODEL_ERROR_DEG = {"shoulder_wrist": 15.0, "elbow_wrist": 20.0, "head_wrist": 10.0,
                   "eye_fingertip": 3.0, "wrist_fingertip": 8.0}


def skeleton_ray(joints: Mapping[str, np.ndarray], model: str, arm: str, *,
                 joint_sigma: float | Callable[[np.ndarray], float] = 0.02) -> Ray | None:
    """The ray of a joint-pair model, or None when a joint is missing or they coincide.

    Args:
        joints: joint name -> (3,) world position (missing or NaN joints are absent).
        model: one of the joint-pair models (see the module docstring).
        arm: ``left`` or ``right``.
        joint_sigma: position noise of each joint (m), or a function of the joint position.
    """
    if arm not in ARMS:
        raise InputError(f"arm must be 'left' or 'right', got {arm!r}")
    if model not in _PAIRS:
        raise InputError(f"unknown skeleton ray model {model!r}; expected one of {sorted(_PAIRS)}")
    a, b = _PAIRS[model](joints, arm)
    if a is None or b is None:
        return None
    v = b - a
    length = float(np.linalg.norm(v))
    if length < 0.03:
        return None
    sa = joint_sigma(a) if callable(joint_sigma) else float(joint_sigma)
    sb = joint_sigma(b) if callable(joint_sigma) else float(joint_sigma)
    sigma = math.hypot(math.atan2(math.hypot(sa, sb), length), math.radians(MODEL_ERROR_DEG[model]))
    return Ray(a, v / length, model, arm, sigma)


def hand_ray(direction_cam: np.ndarray, origin_cam: np.ndarray, cam2world: np.ndarray, arm: str,
             bound_deg: float | None, floor_deg: float = 6.0, sigma_deg: float | None = None,
             end_on_deg: float = 25.0) -> Ray:
    """The hand-geometry direction lifted to the world frame, as a :class:`Ray`.

    ``sigma_deg`` (the estimate's calibrated ``DirectionEstimate.sigma_deg``) is the ray's
    sigma when given. Without it, ``sigma`` combines the noise part, a third of the
    Davis-Kahan bound (the bound sits at about three standard deviations; an uninformative
    bound counts as 30 deg), with ``floor_deg`` for the method's own error. A direction within
    ``end_on_deg`` of the line of sight gets at least 30 deg either way: on real D435 frames of
    hands 2.2 m away the segment's axis lines up with the line of sight (depth noise and mixed
    edge pixels), whatever the finger does.
    """
    r, t = cam2world[:3, :3], cam2world[:3, 3]
    d = r @ np.asarray(direction_cam, float)
    o = r @ np.asarray(origin_cam, float) + t
    b = min(bound_deg if bound_deg is not None else 90.0, 90.0)
    noise = math.radians(b / 3.0) if b < 90.0 else math.radians(30.0)
    sigma = math.hypot(noise, math.radians(floor_deg)) if sigma_deg is None else math.radians(sigma_deg)
    dc = np.asarray(direction_cam, float)
    oc = np.asarray(origin_cam, float)
    sight = abs(float(dc @ oc)) / max(float(np.linalg.norm(dc) * np.linalg.norm(oc)), 1e-12)
    if math.degrees(math.acos(min(sight, 1.0))) < end_on_deg:
        # an axis along the line of sight is what depth noise and mixed edge pixels give a
        # small or distant hand: not evidence of where it points
        sigma = max(sigma, math.radians(30.0))
    return Ray(o, d / np.linalg.norm(d), "hand_geometry", arm, sigma)


def orient_like(ray: Ray, reference: Ray | None) -> Ray:
    """``ray`` turned to point the same way as ``reference`` (the arm tells the hand's sign)."""
    if reference is None or float(ray.direction @ reference.direction) >= 0:
        return ray
    return Ray(ray.origin, -ray.direction, ray.model, ray.arm, ray.sigma_rad)


def fuse_rays(rays: list[Ray], origin: np.ndarray | None = None) -> Ray:
    """Inverse-variance weighted mean of unit directions (a von Mises-Fisher product).

    The origin is ``origin`` when given, else that of the most certain ray.
    """
    if not rays:
        raise InputError("fuse_rays needs at least one ray")
    w = np.array([1.0 / max(r.sigma_rad, 1e-4) ** 2 for r in rays])
    m = sum(wi * r.direction for wi, r in zip(w, rays, strict=True))
    norm = float(np.linalg.norm(m))
    best = rays[int(np.argmax(w))]
    if norm < 1e-9:
        return Ray(best.origin, best.direction, "fused", best.arm, best.sigma_rad)
    sigma = 1.0 / math.sqrt(float(w.sum()))
    return Ray(best.origin if origin is None else np.asarray(origin, float), m / norm, "fused",
               best.arm, sigma)


def elbow_angle_deg(joints: Mapping[str, np.ndarray], arm: str) -> float | None:
    """Eq. 4-6: the angle at the shoulder between shoulder->elbow and shoulder->wrist."""
    s, e, w = (_get(joints, f"{arm}_{k}") for k in ("shoulder", "elbow", "wrist"))
    if s is None or e is None or w is None:
        return None
    vse, vsw = e - s, w - s
    n1, n2 = float(np.linalg.norm(vse)), float(np.linalg.norm(vsw))
    if n1 < 1e-6 or n2 < 1e-6:
        return None
    return math.degrees(math.acos(max(-1.0, min(1.0, float(vse @ vsw) / (n1 * n2)))))


def arm_is_pointing(joints: Mapping[str, np.ndarray], arm: str, *, max_elbow_angle_deg: float = 30.0,
                    min_elevation_deg: float = 30.0, up: np.ndarray | None = None) -> tuple[bool, float | None]:
    """(pointing?, elbow angle) by eq. 4-6 plus an elevation check (the arm is not hanging).

    ``min_elevation_deg`` is the least angle between the shoulder->wrist vector and straight
    down (a hanging arm is at 0 deg).
    """
    theta = elbow_angle_deg(joints, arm)
    if theta is None:
        return False, None
    s, w = _get(joints, f"{arm}_shoulder"), _get(joints, f"{arm}_wrist")
    down = -(np.asarray(up, float) if up is not None else np.array([0.0, 0.0, 1.0]))
    v = w - s  # type: ignore[operator]
    elev = math.degrees(math.acos(max(-1.0, min(1.0, float(v @ down) / max(float(np.linalg.norm(v)), 1e-9)))))
    return (theta <= max_elbow_angle_deg and elev >= min_elevation_deg), theta


def assemble_rays(skeleton: object | None, arm: str, hand: Ray | None, models: tuple[str, ...] | list[str],
                  joint_sigma: float | Callable[[np.ndarray], float] = 0.03, finger: Ray | None = None) -> dict[str, Ray]:
    """Every ray model asked for, for one pointing arm: the skeleton models from the 3D joints
    (``skeleton.joints_world``), the hand-geometry ray (oriented like the shoulder->wrist ray,
    which tells its sign), and ``fused`` (hand geometry with shoulder->wrist, inverse variance).
    ``finger`` is the ``index_finger`` ray when the hand's landmarks gave one. Models that
    cannot be built (missing joints, no hand) are left out."""
    out: dict[str, Ray] = {}
    joints = getattr(skeleton, "joints_world", None)
    need = set(models) | ({"shoulder_wrist", "hand_geometry"} if "fused" in models else set())
    if joints is not None and arm in ARMS:
        for m in SKELETON_MODELS:
            if m in need:
                r = skeleton_ray(joints, m, arm, joint_sigma=joint_sigma)
                if r is not None:
                    out[m] = r
    if hand is not None and "hand_geometry" in need:
        out["hand_geometry"] = orient_like(hand, out.get("shoulder_wrist"))
    if finger is not None and "index_finger" in need:
        out["index_finger"] = finger
    if "fused" in models:
        parts = [out[m] for m in ("hand_geometry", "shoulder_wrist") if m in out]
        if parts:
            out["fused"] = fuse_rays(parts, origin=parts[0].origin)
    return out
