"""Pointing-direction estimators: hand geometry (first seed system)."""

from deixis.direction.hand_geometry import (
    DIRECTION_METHODS,
    DirectionEstimate,
    estimate_direction,
    principal_axes,
    register_method,
)

__all__ = [
    "DIRECTION_METHODS",
    "DirectionEstimate",
    "estimate_direction",
    "principal_axes",
    "register_method",
]
