"""The direction methods' parameters: which a method takes, checked before anything runs.

Every method is called as ``fn(points, axes, **context, **params)``. *Context* arguments are
set by :func:`deixis.direction.estimate_direction` from its own arguments (the human centre,
the arm point, the noise model, the camera, the 2D keypoints); *parameters* are what a user
tunes (``--param n2=3``). A method receives only the context arguments its signature names
(all of them when it takes ``**kwargs``); a parameter it does not name is an error that lists
the ones it has (:func:`check_method_params`), raised before any sample runs.

Example:
    >>> sorted(method_parameters("plane_sweep"))
    ['eps2', 'eps3', 'n2', 'n3']
    >>> check_method_params("pca", {"n2": 3})
    Traceback (most recent call last):
    ...
    deixis.errors.InputError: direction method 'pca' has no parameter 'n2'; its parameters: (none)
"""

from __future__ import annotations

import inspect
import math
import numbers
from collections.abc import Callable, Mapping
from functools import lru_cache
from typing import Any

import numpy as np

from deixis.direction.distal import distal_line
from deixis.direction.keypoints import keypoint_line
from deixis.direction.plane_sweep import plane_sweep_paper, plane_sweep_reference
from deixis.direction.refine import keypoint_refined
from deixis.errors import InputError, shown

__all__ = ["CONTEXT_ARGS", "DEFAULT_METHOD", "DIRECTION_METHODS", "MethodFn", "check_method_params", "context_for",
           "list_methods", "method_parameters", "register_method", "value_kind_error"]

#: Arguments :func:`deixis.direction.estimate_direction` passes to methods that name them.
CONTEXT_ARGS = ("human_center", "arm_point", "noise", "focal_px", "min_refined_points",
                "pixels_uv", "index_mcp_px", "index_tip_px", "intrinsics")


@lru_cache(maxsize=64)
def _signature(fn: Callable[..., Any]) -> tuple[dict[str, Any] | None, tuple[str, ...] | None]:
    """(tunable parameters with defaults, or None for any; context names, or None for all)."""
    try:
        sig = inspect.signature(fn)
    except (TypeError, ValueError):
        return None, None
    ps = list(sig.parameters.values())[2:]  # after (points, axes)
    var_kw = any(p.kind is inspect.Parameter.VAR_KEYWORD for p in ps)
    named = [p for p in ps if p.kind in (inspect.Parameter.KEYWORD_ONLY, inspect.Parameter.POSITIONAL_OR_KEYWORD)]
    params = {p.name: p.default for p in named if p.name not in CONTEXT_ARGS}
    context = tuple(p.name for p in named if p.name in CONTEXT_ARGS)
    return (None if var_kw else params), (None if var_kw else context)


def _resolve(method: str | Callable[..., Any] | None) -> tuple[str, Callable[..., Any]]:
    if callable(method):
        return getattr(method, "__name__", "custom"), method
    name = method or DEFAULT_METHOD
    if name not in DIRECTION_METHODS:
        raise InputError(f"unknown direction method {name!r}; expected one of {sorted(DIRECTION_METHODS)}")
    return name, DIRECTION_METHODS[name]


def method_parameters(method: str | Callable[..., Any] | None) -> dict[str, Any] | None:
    """The tunable parameters of a method and their defaults (None: it takes any keyword)."""
    params = _signature(_resolve(method)[1])[0]
    return None if params is None else dict(params)


def list_methods() -> dict[str, dict[str, Any] | None]:
    """Every registered method with its parameters (for a CLI's ``--method`` / ``--param``)."""
    return {name: method_parameters(fn) for name, fn in DIRECTION_METHODS.items()}


def value_kind_error(value: Any, default: Any) -> str | None:
    """What a parameter's ``value`` should have been, judged by the kind of its ``default`` (None:
    it fits, or the default says nothing): a whole number for an int default, a finite number
    for a float one, true or false for a bool, a name for a string."""
    if isinstance(default, bool):
        return None if isinstance(value, bool | np.bool_) else "true or false"
    if isinstance(default, int):
        return None if isinstance(value, numbers.Integral) and not isinstance(value, bool) else "a whole number"
    if isinstance(default, float):
        ok = isinstance(value, numbers.Real) and not isinstance(value, bool) and math.isfinite(value)
        return None if ok else "a finite number"
    if isinstance(default, str):
        return None if isinstance(value, str) else "a name"
    return None


def check_method_params(method: str | Callable[..., Any] | None, params: Mapping[str, Any]) -> None:
    """Raise :class:`~deixis.errors.InputError` when ``params`` holds a name the method lacks or
    a value not of its default's kind (:func:`value_kind_error`; ``method`` None: the default
    method)."""
    name, fn = _resolve(method)
    allowed, _ = _signature(fn)
    if allowed is None:
        return
    for key in params:
        if key in CONTEXT_ARGS:
            raise InputError(f"{key!r} is set by estimate_direction itself, not a parameter of "
                             f"direction method {name!r}")
        if key not in allowed:
            valid = ", ".join(sorted(allowed)) or "(none)"
            raise InputError(f"direction method {name!r} has no parameter {key!r}; its parameters: {valid}")
        want = value_kind_error(params[key], allowed[key])
        if want is not None:
            raise InputError(f"direction method {name!r}: parameter {key} expects {want} (default "
                             f"{allowed[key]!r}), got {shown(params[key])}")


def context_for(fn: Callable[..., Any], context: Mapping[str, Any]) -> dict[str, Any]:
    """The context arguments ``fn`` takes."""
    _, names = _signature(fn)
    if names is None:
        return dict(context)
    return {k: context[k] for k in names if k in context}


# --------------------------------------------------------------------------------------------
# the methods: each takes (points, axes, <the context arguments it names>, <its parameters>)
# and returns (mask of the pointing part, notes[, direction[, info]])

#: ``fn(points, axes, **params) -> (mask, notes)`` or ``(mask, notes, direction[, info])``;
#: context arguments it names (``human_center``, ``noise``, ``focal_px``, ``pixels_uv``, ...)
#: are filled in by :func:`estimate_direction`.
MethodFn = Callable[..., tuple[Any, ...]]


def _method_pca(points: np.ndarray, axes: np.ndarray) -> tuple[np.ndarray, list[str]]:
    return np.ones(len(points), bool), []


def _method_paper(points: np.ndarray, axes: np.ndarray, n2: int = 4, eps2: float = 0.33,
                  n3: int = 3, eps3: float = 0.33) -> tuple[np.ndarray, list[str]]:
    return plane_sweep_paper(points, axes, n2=n2, eps2=eps2, n3=n3, eps3=eps3), []


def _method_reference(points: np.ndarray, axes: np.ndarray, n_first: int = 4,
                      div_first: int = 3, n_second: int = 3, div_second: int = 3,
                      min_refined_points: int = 10) -> tuple[np.ndarray, list[str]]:
    return plane_sweep_reference(points, axes, n_first=n_first, div_first=div_first,
                                 n_second=n_second, div_second=div_second,
                                 min_refined_points=min_refined_points)


DIRECTION_METHODS: dict[str, MethodFn] = {
    "plane_sweep": _method_paper,
    "plane_sweep_ref": _method_reference,
    "pca": _method_pca,
    "distal_line": distal_line,
    "keypoint_line": keypoint_line,
    "keypoint_refined": keypoint_refined,
}

#: The default method, chosen by measurement (see README, "Accuracy").
DEFAULT_METHOD = "keypoint_refined"


def register_method(name: str, fn: MethodFn) -> None:
    """Add a direction method: ``fn(points, axes, **params) -> (mask, notes)``.

    Its parameters are the keyword arguments it names (besides the context arguments of
    :data:`deixis.direction.registry.CONTEXT_ARGS`); a method taking ``**kwargs`` accepts any.
    """
    DIRECTION_METHODS[name] = fn
