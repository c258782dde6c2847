"""Pointing-direction estimators: hand geometry (first seed system), 2D keypoints lifted with
depth, the methods' parameter registry and the predicted uncertainty."""

from deixis.direction.axes import principal_axes
from deixis.direction.hand_geometry import DirectionEstimate, estimate_direction
from deixis.direction.registry import (
    DEFAULT_METHOD,
    DIRECTION_METHODS,
    check_method_params,
    list_methods,
    method_parameters,
    register_method,
)

__all__ = [
    "DEFAULT_METHOD",
    "DIRECTION_METHODS",
    "DirectionEstimate",
    "check_method_params",
    "estimate_direction",
    "list_methods",
    "method_parameters",
    "principal_axes",
    "register_method",
]
