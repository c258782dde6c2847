"""The referencing core, written once: an episode's ray and its uncertainty, and a ray resolved
against the scene with a user's calibration.

The live pipeline (:mod:`deixis.pipeline`), the skeleton-file chain (``deixis targets`` /
``deixis calibrate``, :mod:`deixis.referencing.skeletons`) and the thesis' experiments
(:mod:`deixis.experiments`) all call these, and nothing else:

- :func:`episode_sigma`: the angular sigma of an ended episode's stabilised ray. The thesis'
  stabilised ray averages the middle half of the episode's frames, so its noise is those frames'
  mean sigma over the square root of their count; ``floor_rad`` (0.02 rad, 1.1 deg) stands for
  what averaging cannot remove (the person's own aiming error).
- :func:`episode_ray`: that stabilised ray as a :class:`~deixis.direction.skeleton.Ray`.
- :func:`resolve`: the first plane hit, the target and its probabilities (:func:`deixis.targets.resolve_ray`)
  with a user's :class:`~deixis.calibration.CalibrationProfile`. A direction offset (for point
  targets) turns the ray first; a plane calibration corrects the hit on its plane, and the
  target is then the one on that plane nearest the corrected hit (eq. 15).
- :func:`~deixis.direction.skeleton.assemble_rays`: every ray model of one pointing arm.

Example:
    >>> res = resolve(scene, ray, profiles.get("alice"))  # doctest: +SKIP
    >>> res.target, res.calibrated  # doctest: +SKIP
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from deixis.calibration import CalibrationProfile
from deixis.direction.skeleton import Ray, assemble_rays
from deixis.targets import Scene, resolve_ray
from deixis.temporal import Episode, stabilise

__all__ = ["Resolved", "assemble_rays", "episode_ray", "episode_sigma", "resolve"]

#: what averaging over an episode cannot remove (rad)
SIGMA_FLOOR_RAD = 0.02


@dataclass(frozen=True, eq=False)
class Resolved:
    """Where a ray lands: the hit (world, m), its plane, the chosen target, every target's
    probability, the ray's direction used (after a direction offset) and whether a calibration
    was applied."""

    hit: np.ndarray | None
    plane: str | None
    target: str | None
    probabilities: dict[str, float] = field(default_factory=dict)
    direction: np.ndarray | None = None
    calibrated: bool = False


def episode_sigma(frame_sigmas_rad: Sequence[float], floor_rad: float = SIGMA_FLOOR_RAD) -> float:
    """Sigma (rad) of a stabilised ray from the sigmas of the frames it averages (see the module
    docstring); 0.1 rad without any."""
    if not frame_sigmas_rad:
        return 0.1
    return float(np.mean(frame_sigmas_rad)) / math.sqrt(len(frame_sigmas_rad)) + floor_rad


def episode_ray(ep: Episode, model: str) -> Ray:
    """The stabilised ray of an episode (the thesis' middle half of its frames), with the sigma
    of :func:`episode_sigma` over those frames (each frame's sigma is its ``extra["sigma"]``)."""
    o, d, used = stabilise(np.array(ep.origins), np.array(ep.directions))
    sigmas = [float(s) for x in ep.extra[used] if (s := x.get("sigma")) is not None]
    return Ray(o, d, model, ep.arm, episode_sigma(sigmas))


def resolve(scene: Scene, ray: Ray, profile: CalibrationProfile | None = None, *,
            planes: Sequence[str] | None = None) -> Resolved:
    """The ray against the scene, with the user's calibration when given (module docstring).
    ``planes`` limits the planes tried (a calibration task names its plane)."""
    d = ray.direction
    offset = profile.direction_offset if profile is not None and not profile.planes else None
    if offset is not None:
        d = offset.apply(d)
    res = resolve_ray(scene, ray.origin, d, ray.sigma_rad, planes=list(planes) if planes is not None else None)
    hit, target = res.hit, res.target
    calibrated = offset is not None
    if profile is not None and hit is not None and res.plane in profile.planes:
        hit = profile.planes[res.plane].apply_world(hit, scene.plane(res.plane))
        cands = [t for t in scene.targets if t.plane == res.plane]
        if cands:
            target = min(cands, key=lambda t: float(np.linalg.norm(hit - t.center))).id
        calibrated = True
    return Resolved(hit, res.plane, target, res.probabilities, d, calibrated)
