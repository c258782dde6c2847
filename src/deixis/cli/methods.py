"""Checking a direction method name and its ``--param`` values before any sample runs.

The names come from the method registry (:data:`deixis.direction.DIRECTION_METHODS`) and the
parameters from each method's signature (:func:`deixis.direction.registry.check_method_params`),
plus the segmentation and noise options that every method takes; a typo exits 2 naming the
valid choices instead of failing once per sample.
"""

from __future__ import annotations

from typing import Any

from deixis.errors import InputError

__all__ = ["COMMON", "check_method"]

#: options of ``estimate_hand_direction`` (the stage), valid for every method
COMMON = ("score", "sign", "noise", "threshold_m", "min_points")


def check_method(name: str | None, params: dict[str, Any], option: str = "--method") -> str:
    """The method name (default filled in); raises InputError for an unknown name or parameter."""
    from deixis.direction import DEFAULT_METHOD, DIRECTION_METHODS
    from deixis.direction.registry import check_method_params

    method = name or DEFAULT_METHOD
    if method not in DIRECTION_METHODS:
        raise InputError(f"{option}: unknown direction method {method!r}; expected one of "
                         f"{sorted(DIRECTION_METHODS)}")
    try:
        check_method_params(method, {k: v for k, v in params.items() if k not in COMMON})
    except InputError as exc:
        raise InputError(f"--param: {exc} (every method also takes {', '.join(COMMON)})") from None
    return method
