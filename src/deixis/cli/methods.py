"""Checking a direction method name and its ``--param`` values before any sample runs.

The valid names come from the method registry (:data:`deixis.direction.DIRECTION_METHODS`), the
valid parameters from each method's signature (plus the segmentation and noise parameters that
every method takes), so a typo exits 2 naming the choices instead of failing once per sample.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable
from typing import Any

from deixis.errors import InputError

__all__ = ["check_method", "method_parameters"]

#: keywords that ``estimate_hand_direction`` / ``estimate_direction`` take for every method
COMMON = ("threshold_m", "min_points", "score", "noise", "sign", "sigma_star_m", "min_refined_points")
_POSITIONAL = ("points", "axes")


def _keywords(fn: Callable[..., Any]) -> tuple[set[str], bool]:
    """Keyword names of ``fn`` and whether it forwards other keywords (``**params``)."""
    try:
        sig = inspect.signature(fn)
    except (TypeError, ValueError):
        return set(), True
    names = {n for n, p in sig.parameters.items()
             if n not in _POSITIONAL and p.kind in (p.KEYWORD_ONLY, p.POSITIONAL_OR_KEYWORD)}
    forwards = any(p.kind is p.VAR_KEYWORD and n != "_" for n, p in sig.parameters.items())
    return names, forwards


def method_parameters(name: str) -> set[str] | None:
    """The parameters a registered method accepts, or None when they cannot be known."""
    from deixis.direction import DIRECTION_METHODS

    fn = DIRECTION_METHODS[name]
    names, forwards = _keywords(fn)
    target = getattr(fn, "__wrapped__", None)
    if forwards and target is None and name == "distal_line":
        from deixis.direction.distal import distal_line as target
    if forwards:
        if target is None:
            return None
        more, still = _keywords(target)
        if still:
            return None
        names |= more
    return names - {"human_center", "arm_point", "focal_px"}


def check_method(name: str | None, params: dict[str, Any], option: str = "--method") -> str:
    """The method name (default filled in); raises InputError for an unknown name or parameter."""
    from deixis.direction import DIRECTION_METHODS
    from deixis.direction.hand_geometry import DEFAULT_METHOD

    method = name or DEFAULT_METHOD
    if method not in DIRECTION_METHODS:
        raise InputError(f"{option}: unknown direction method {method!r}; expected one of "
                         f"{sorted(DIRECTION_METHODS)}")
    own = method_parameters(method)
    if own is None:
        return method
    allowed = own | set(COMMON)
    unknown = sorted(set(params) - allowed)
    if unknown:
        listed = ", ".join(sorted(own)) or "none"
        raise InputError(f"--param {unknown[0]}: {method} has no such parameter; its parameters: {listed} "
                         f"(and for every method: {', '.join(COMMON)})")
    return method
