"""Checking a direction method name and its ``--param`` values before any sample runs.

The names come from the method registry (:data:`deixis.direction.DIRECTION_METHODS`) and the
parameters from each method's signature (:func:`deixis.direction.registry.check_method_params`),
plus the segmentation and noise options that every method takes; a typo exits 2 naming the
valid choices instead of failing once per sample. A value must be of its default's kind (a
whole number for ``n2=4``, a number for ``eps2=0.33``), so ``n2=abc`` or ``n2=3.5`` is refused
here too, not met as a Python error (or a silent fraction) inside every sample.
"""

from __future__ import annotations

import math
from typing import Any

from deixis.errors import InputError, shown

__all__ = ["COMMON", "check_method"]

#: options of ``estimate_hand_direction`` (the stage), valid for every method
COMMON = ("score", "sign", "noise", "threshold_m", "min_points")


def _kind_error(key: str, value: Any, default: Any) -> str | None:
    """What ``value`` should have been, given the parameter's default (None: it fits)."""
    if isinstance(default, bool):
        return None if isinstance(value, bool) else "true or false"
    if isinstance(default, int):
        return None if isinstance(value, int) and not isinstance(value, bool) else "a whole number"
    if isinstance(default, float):
        ok = isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)
        return None if ok else "a finite number"
    if isinstance(default, str):
        return None if isinstance(value, str) else "a name"
    return None


def _common_error(key: str, value: Any) -> str | None:
    from deixis.estimate import SIGN_RULES
    from deixis.noise import NOISE_MODELS
    from deixis.segment import SCORES

    choices = {"score": SCORES, "sign": SIGN_RULES, "noise": tuple(sorted(NOISE_MODELS))}
    if key in choices:
        return None if value in choices[key] else f"one of {', '.join(choices[key])}"
    if key == "threshold_m":
        ok = isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value) and value > 0
        return None if ok else "a finite number of metres > 0"
    if key == "min_points":
        ok = value == "auto" or (isinstance(value, int) and not isinstance(value, bool) and value >= 1)
        return None if ok else "a whole number >= 1 or auto"
    return None


def check_method(name: str | None, params: dict[str, Any], option: str = "--method") -> str:
    """The method name (default filled in); raises InputError for an unknown name or parameter,
    or a value of the wrong kind."""
    from deixis.direction import DEFAULT_METHOD, DIRECTION_METHODS
    from deixis.direction.registry import check_method_params, method_parameters

    method = name or DEFAULT_METHOD
    if method not in DIRECTION_METHODS:
        raise InputError(f"{option}: unknown direction method {method!r}; expected one of "
                         f"{sorted(DIRECTION_METHODS)}")
    own = {k: v for k, v in params.items() if k not in COMMON}
    try:
        check_method_params(method, own)
    except InputError as exc:
        raise InputError(f"--param: {exc} (every method also takes {', '.join(COMMON)})") from None
    defaults = method_parameters(method) or {}
    for key, value in params.items():
        if key in COMMON:
            want, extra = _common_error(key, value), ""
        else:
            want, extra = _kind_error(key, value, defaults.get(key)), f" (default {defaults.get(key)!r})"
        if want is not None:
            raise InputError(f"--param {key}: expected {want}{extra}, got {shown(value)}")
    return method
