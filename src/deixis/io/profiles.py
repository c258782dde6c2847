"""Calibration profile files (JSON, see :mod:`deixis.calibration`): read and write.

Example:
    >>> save_profiles("profiles.json", {"anna": profile})  # doctest: +SKIP
    >>> load_profiles("profiles.json")["anna"].planes  # doctest: +SKIP
"""

from __future__ import annotations

import json
from pathlib import Path

from deixis.calibration import CalibrationProfile, profiles_from_dict, profiles_to_dict
from deixis.io.structured import load_structured

__all__ = ["load_profiles", "save_profiles"]


def save_profiles(path: str | Path, profiles: dict[str, CalibrationProfile]) -> Path:
    """Write profiles as JSON; returns the path."""
    p = Path(path)
    p.write_text(json.dumps(profiles_to_dict(profiles), indent=1), encoding="utf-8")
    return p


def load_profiles(path: str | Path) -> dict[str, CalibrationProfile]:
    """Read profiles; errors name the file and the user / plane key."""
    p = Path(path)
    return profiles_from_dict(load_structured(p, "calibration file", fmt="json"), f"calibration file {p}")
