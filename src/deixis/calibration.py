"""Per-user pointing calibration (the second system, section 3.3).

The user points at known calibration targets; the estimated hit points are averaged per target
and a linear regression maps them to the true target centres, per plane, in the plane's own
2D coordinates. ``model="per_axis"`` (the thesis: ``u' = a u + b`` and ``v' = c v + d``,
needs 2 targets) or ``"affine"`` (a full 2D affine map, needs 3). For point targets, which have
no plane, a *direction offset* calibration stores the mean azimuth / elevation error of the
rays (world frame) and removes it.

Profiles are JSON keyed by user name (or person id); :mod:`deixis.io.profiles` converts,
reads and writes them::

    {"users": {"anna": {"planes": {"ceiling": {"model": "per_axis", "coef": [[a, b], [c, d]]}},
                         "direction_offset": {"azimuth_deg": 1.2, "elevation_deg": -4.0}}}}

Example:
    >>> cal = fit_plane_calibration(est_uv, true_uv)  # doctest: +SKIP
    >>> cal.apply(np.array([0.1, 0.2]))  # doctest: +SKIP
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from deixis.errors import InputError
from deixis.targets import Plane

__all__ = [
    "CalibrationProfile",
    "DirectionOffset",
    "PlaneCalibration",
    "fit_direction_offset",
    "fit_plane_calibration",
]

MODELS = ("per_axis", "affine")


@dataclass(frozen=True, eq=False)
class PlaneCalibration:
    """A linear map of plane coordinates (u, v) -> corrected (u, v)."""

    model: str
    coef: np.ndarray  # per_axis: (2, 2) rows [scale, offset]; affine: (2, 3)

    def apply(self, uv: np.ndarray) -> np.ndarray:
        p = np.asarray(uv, float)
        if self.model == "per_axis":
            return np.stack([self.coef[0, 0] * p[..., 0] + self.coef[0, 1],
                             self.coef[1, 0] * p[..., 1] + self.coef[1, 1]], axis=-1)
        return np.asarray(p @ self.coef[:, :2].T + self.coef[:, 2], dtype=np.float64)

    def apply_world(self, hit: np.ndarray, plane: Plane) -> np.ndarray:
        """Correct a world-frame hit point on ``plane``."""
        uv = plane.to_plane_coords(hit)
        c = self.apply(uv)
        u, v = plane.axes
        return np.asarray(plane.point + c[0] * u + c[1] * v, dtype=np.float64)



def fit_plane_calibration(estimated_uv: np.ndarray, true_uv: np.ndarray, model: str = "per_axis") -> PlaneCalibration:
    """Least-squares fit from per-target mean estimated points to the true centres.

    Args:
        estimated_uv: (K, 2) mean estimated hit per calibration target (plane coordinates).
        true_uv: (K, 2) the targets' centres.
        model: ``per_axis`` (>= 2 targets, distinct per axis) or ``affine`` (>= 3, not collinear).
    """
    e = np.asarray(estimated_uv, float).reshape(-1, 2)
    t = np.asarray(true_uv, float).reshape(-1, 2)
    if model not in MODELS:
        raise InputError(f"calibration model must be one of {MODELS}, got {model!r}")
    if len(e) != len(t):
        raise InputError(f"{len(e)} estimated points for {len(t)} targets")
    if model == "per_axis":
        if len(e) < 2:
            raise InputError("per_axis calibration needs at least 2 calibration targets")
        coef = np.zeros((2, 2))
        for k in range(2):
            if np.ptp(e[:, k]) < 1e-6:
                coef[k] = [1.0, float(np.mean(t[:, k] - e[:, k]))]  # offset only
            else:
                a, b = np.polyfit(e[:, k], t[:, k], 1)
                coef[k] = [a, b]
        return PlaneCalibration(model, coef)
    if len(e) < 3:
        raise InputError("affine calibration needs at least 3 calibration targets")
    a = np.c_[e, np.ones(len(e))]
    if np.linalg.matrix_rank(a) < 3:
        raise InputError("affine calibration needs calibration targets that are not collinear")
    sol, *_ = np.linalg.lstsq(a, t, rcond=None)
    return PlaneCalibration(model, sol.T)


def _az_el(d: np.ndarray) -> tuple[float, float]:
    d = d / np.linalg.norm(d)
    return math.atan2(d[1], d[0]), math.asin(max(-1.0, min(1.0, d[2])))


@dataclass(frozen=True)
class DirectionOffset:
    """Mean azimuth / elevation error of a user's rays (degrees, world frame)."""

    azimuth_deg: float = 0.0
    elevation_deg: float = 0.0

    def apply(self, direction: np.ndarray) -> np.ndarray:
        az, el = _az_el(np.asarray(direction, float))
        az -= math.radians(self.azimuth_deg)
        el -= math.radians(self.elevation_deg)
        return np.array([math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el)])


def fit_direction_offset(estimated: np.ndarray, true: np.ndarray) -> DirectionOffset:
    """Mean (azimuth, elevation) difference between estimated and true directions."""
    e = np.asarray(estimated, float).reshape(-1, 3)
    t = np.asarray(true, float).reshape(-1, 3)
    if len(e) == 0 or len(e) != len(t):
        raise InputError("direction offset needs equally many (>= 1) estimated and true directions")
    daz, del_ = [], []
    for a, b in zip(e, t, strict=True):
        (az1, el1), (az2, el2) = _az_el(a), _az_el(b)
        daz.append(math.degrees(math.atan2(math.sin(az1 - az2), math.cos(az1 - az2))))
        del_.append(math.degrees(el1 - el2))
    return DirectionOffset(float(np.mean(daz)), float(np.mean(del_)))


@dataclass
class CalibrationProfile:
    """One user's calibration: per plane maps and a direction offset."""

    planes: dict[str, PlaneCalibration] = field(default_factory=dict)
    direction_offset: DirectionOffset | None = None


