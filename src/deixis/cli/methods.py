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
    from deixis.direction.registry import check_method_params, method_parameters, value_kind_error

    method = name or DEFAULT_METHOD
    if method not in DIRECTION_METHODS:
        raise InputError(f"{option}: unknown direction method {method!r}; expected one of "
                         f"{sorted(DIRECTION_METHODS)}")
    defaults = method_parameters(method) or {}
    for key, value in params.items():
        if key in COMMON:
            want, extra = _common_error(key, value), ""
        else:
            want, extra = value_kind_error(value, defaults.get(key)), f" (default {defaults.get(key)!r})"
        if want is not None:
            raise InputError(f"--param {key}: expected {want}{extra}, got {shown(value)}")
    try:
        check_method_params(method, {k: v for k, v in params.items() if k not in COMMON})
    except InputError as exc:
        raise InputError(f"--param: {exc} (every method also takes {', '.join(COMMON)})") from None
    return method
