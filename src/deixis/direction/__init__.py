"""Pointing-direction estimators: hand geometry (first seed system), 2D keypoints lifted with
depth, the methods' parameter registry and the predicted uncertainty."""

from deixis.direction.hand_geometry import (
    DEFAULT_METHOD,
    DIRECTION_METHODS,
    DirectionEstimate,
    estimate_direction,
    principal_axes,
    register_method,
)
from deixis.direction.registry import check_method_params, list_methods, method_parameters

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
