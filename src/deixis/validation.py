"""Checks of values read at the boundary, written once: each returns the value in its checked
type or raises :class:`deixis.errors.InputError` naming where the value came from and what was
expected (values in messages are cut to a bounded length).

Example:
    >>> positive_int("width", 640, "camera.json")
    640
    >>> unit(np.array([3.0, 0.0, 4.0])).tolist()
    [0.6, 0.0, 0.8]
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from deixis.errors import InputError, shown

__all__ = [
    "finite_number",
    "non_negative_int",
    "non_negative_number",
    "number",
    "positive_int",
    "positive_number",
    "unit",
    "vec3",
]


def _at(where: str) -> str:
    return f"{where}: " if where else ""


def number(name: str, value: Any, where: str = "") -> float:
    """A real number (int or float, not bool) as a float; huge integers are refused."""
    if isinstance(value, bool) or not isinstance(value, int | float | np.floating | np.integer):
        raise InputError(f"{_at(where)}{name} must be a number, got {type(value).__name__} {shown(value)}")
    try:
        return float(value)
    except OverflowError:
        raise InputError(f"{_at(where)}{name} must be a finite number, got a {len(str(value))}-digit integer") from None


def finite_number(name: str, value: Any, where: str = "", *, limit: float | None = None) -> float:
    """A finite number, within +-``limit`` when given."""
    if isinstance(value, bool) or not isinstance(value, int | float | np.floating | np.integer):
        raise InputError(f"{_at(where)}{name} must be a finite number, got {type(value).__name__} {shown(value)}")
    v = number(name, value, where)
    if not math.isfinite(v):
        raise InputError(f"{_at(where)}{name} must be finite, got {shown(value)}")
    if limit is not None and abs(v) > limit:
        raise InputError(f"{_at(where)}{name} must be within +-{limit:g}, got {shown(value)}")
    return v


def non_negative_number(name: str, value: Any, where: str = "", *, unit_name: str = "") -> float:
    """A finite number >= 0 (``unit_name``, e.g. "seconds", is named in the message)."""
    ok = not isinstance(value, bool) and isinstance(value, int | float | np.floating | np.integer)
    v = number(name, value, where) if ok else math.nan
    if not ok or not math.isfinite(v) or v < 0:
        what = f" ({unit_name})" if unit_name else ""
        raise InputError(f"{_at(where)}{name} must be a number >= 0{what}, got {shown(value)}")
    return v


def positive_number(name: str, value: Any, where: str = "", *, low: float | None = None,
                    high: float | None = None, unit_name: str = "") -> float:
    """A finite number > 0 (and within ``low``..``high`` when given)."""
    v = number(name, value, where)
    if not math.isfinite(v) or v <= 0:
        raise InputError(f"{_at(where)}{name} must be a finite number > 0, got {shown(value)}")
    if (low is not None and v < low) or (high is not None and v > high):
        rng = f"{low if low is not None else 0:g}..{high if high is not None else math.inf:g}"
        raise InputError(f"{_at(where)}{name} must be in {rng}{' ' + unit_name if unit_name else ''}, "
                         f"got {shown(value)}")
    return v


def positive_int(name: str, value: Any, where: str = "", *, high: int | None = None) -> int:
    """A whole number >= 1 (and <= ``high`` when given); 3.0 counts, 3.5 does not."""
    if isinstance(value, bool) or not isinstance(value, int | np.integer | float):
        raise InputError(f"{_at(where)}{name} must be a whole number, got {type(value).__name__} {shown(value)}")
    if isinstance(value, float) and not value.is_integer():
        raise InputError(f"{_at(where)}{name} must be a whole number, got {shown(value)}")
    v = int(value)
    if v < 1 or (high is not None and v > high):
        rng = f"1..{high}" if high is not None else ">= 1"
        raise InputError(f"{_at(where)}{name} must be a whole number {'in ' if high else ''}{rng}, got {shown(value)}")
    return v


def non_negative_int(name: str, value: Any, where: str = "") -> int:
    """A whole number >= 0."""
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 0:
        raise InputError(f"{_at(where)}{name} must be a whole number >= 0, got {shown(value)}")
    return int(value)


def unit(v: np.ndarray) -> np.ndarray:
    """``v`` scaled to length 1 (scaled by its largest entry first, so (1e308, 0, 0) does not
    overflow); the caller makes sure ``v`` is not zero."""
    a = np.asarray(v, dtype=np.float64)
    a = a / np.max(np.abs(a))
    return np.asarray(a / np.linalg.norm(a), dtype=np.float64)


def vec3(value: Any, where: str, what: str, bound_m: float | None = 1e6, *,
         unit_name: str = "metres") -> np.ndarray:
    """Three finite numbers ``[x, y, z]`` (in ``unit_name``; within +-``bound_m`` when given)."""
    if not isinstance(value, list | tuple) or len(value) != 3:
        raise InputError(f"{where}: {what} must be 3 numbers [x, y, z], got {shown(value)}")
    if any(isinstance(x, bool) or not isinstance(x, int | float) for x in value):
        raise InputError(f"{where}: {what} must be 3 numbers [x, y, z], got {shown(value)}")
    try:
        v = np.array([float(x) for x in value])
    except (TypeError, ValueError, OverflowError):
        v = np.full(3, np.nan)  # a 400-digit integer: not a finite float
    if not np.all(np.isfinite(v)):
        raise InputError(f"{where}: {what} must be finite {unit_name}, got {shown(value)}")
    if bound_m is not None and np.any(np.abs(v) > bound_m):
        raise InputError(f"{where}: {what} must be within +-{bound_m:g} m, got {shown(value)}")
    return v
