"""Calibration profile files (JSON, see :mod:`deixis.calibration`): convert, read and write.

The file is ``{"users": {name: profile}}``; a profile has ``planes`` (per plane ``model`` and
``coef``, rounded to 6 decimals) and an optional ``direction_offset`` (``azimuth_deg``,
``elevation_deg``).

Example:
    >>> save_profiles("profiles.json", {"anna": profile})  # doctest: +SKIP
    >>> load_profiles("profiles.json")["anna"].planes  # doctest: +SKIP
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from deixis.calibration import MODELS, CalibrationProfile, DirectionOffset, PlaneCalibration
from deixis.errors import InputError
from deixis.io.structured import load_structured

__all__ = ["load_profiles", "profile_to_dict", "profiles_from_dict", "profiles_to_dict", "save_profiles"]


def _plane_to_dict(cal: PlaneCalibration) -> dict[str, Any]:
    return {"model": cal.model, "coef": np.round(cal.coef, 6).tolist()}


def profile_to_dict(profile: CalibrationProfile) -> dict[str, Any]:
    """One profile as its JSON mapping (``planes``, and ``direction_offset`` when it has one)."""
    out: dict[str, Any] = {"planes": {k: _plane_to_dict(v) for k, v in profile.planes.items()}}
    if profile.direction_offset is not None:
        out["direction_offset"] = {"azimuth_deg": profile.direction_offset.azimuth_deg,
                                   "elevation_deg": profile.direction_offset.elevation_deg}
    return out


def profiles_to_dict(profiles: dict[str, CalibrationProfile]) -> dict[str, Any]:
    """Profiles as the JSON mapping ``{"users": {name: profile}}`` (see the module docstring)."""
    return {"users": {str(k): profile_to_dict(v) for k, v in profiles.items()}}


def profiles_from_dict(data: Any, where: str = "calibration") -> dict[str, CalibrationProfile]:
    """Profiles from the JSON mapping; errors name ``where`` and the user / plane key."""
    if not isinstance(data, dict) or not isinstance(data.get("users"), dict):
        raise InputError(f"{where}: expected {{\"users\": {{name: profile}}}}")
    out: dict[str, CalibrationProfile] = {}
    for user, prof in data["users"].items():
        at = f"{where} users.{user}"
        if not isinstance(prof, dict):
            raise InputError(f"{at}: a profile must be an object")
        planes = {}
        for name, c in (prof.get("planes") or {}).items():
            if not isinstance(c, dict) or c.get("model") not in MODELS:
                raise InputError(f"{at}.planes.{name}: model must be one of {MODELS}")
            try:
                coef = np.asarray(c.get("coef"), dtype=float)
            except (TypeError, ValueError):
                coef = np.zeros(0)
            want = (2, 2) if c["model"] == "per_axis" else (2, 3)
            if coef.shape != want or not np.all(np.isfinite(coef)):
                raise InputError(f"{at}.planes.{name}: coef must be finite numbers of shape {want}")
            planes[name] = PlaneCalibration(c["model"], coef)
        off = prof.get("direction_offset")
        d = None
        if off is not None:
            try:
                d = DirectionOffset(float(off["azimuth_deg"]), float(off["elevation_deg"]))
            except (KeyError, TypeError, ValueError):
                raise InputError(f"{at}.direction_offset: needs azimuth_deg and elevation_deg numbers") from None
        out[str(user)] = CalibrationProfile(planes, d)
    return out


def save_profiles(path: str | Path, profiles: dict[str, CalibrationProfile]) -> Path:
    """Write profiles as JSON; returns the path."""
    p = Path(path)
    p.write_text(json.dumps(profiles_to_dict(profiles), indent=1), encoding="utf-8")
    return p


def load_profiles(path: str | Path) -> dict[str, CalibrationProfile]:
    """Read profiles; errors name the file and the user / plane key."""
    p = Path(path)
    return profiles_from_dict(load_structured(p, "calibration file", fmt="json"), f"calibration file {p}")
