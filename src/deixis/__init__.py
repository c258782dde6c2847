"""deixis: understand human pointing from an RGB-D camera.

Is this person pointing, in which 3D direction, at what, and how sure. The public API:

- camera and frames: :class:`Camera`, :class:`Intrinsics`, :class:`RGBDFrame`, :class:`Box`,
  :func:`load_camera`, :func:`save_camera`, :func:`camera_from_dict`,
  :func:`camera_from_camera_info`, :func:`points_from_depth`, :func:`project_points`;
- 3D segments and directions: :func:`segment_box`, :func:`estimate_direction`,
  :func:`estimate_hand_direction`, :class:`DirectionEstimate`;
- noise and bounds: :func:`get_noise_model`, :func:`davis_kahan_bound`;
- errors: :class:`DeixisError`, :class:`InputError` and friends.

Sub-packages: ``deixis.synth`` (synthetic scenes), ``deixis.io`` (readers and writers),
``deixis.direction`` (direction methods).
"""

from deixis.camera import Camera, Intrinsics, points_from_depth, project_points
from deixis.direction.hand_geometry import DirectionEstimate, estimate_direction
from deixis.direction.registry import DIRECTION_METHODS
from deixis.errors import (
    DeixisError,
    InputError,
    InputTypeError,
    MissingDependencyError,
    OutputExistsError,
    SourceError,
)
from deixis.estimate import HandDirection, estimate_hand_direction
from deixis.frame import Box, RGBDFrame
from deixis.io.cameras import camera_from_camera_info, camera_from_dict, load_camera, save_camera
from deixis.noise import davis_kahan_bound, get_noise_model
from deixis.segment import Segment, segment_box

__version__ = "0.1.0"

__all__ = [
    "DIRECTION_METHODS",
    "Box",
    "Camera",
    "DeixisError",
    "DirectionEstimate",
    "HandDirection",
    "InputError",
    "InputTypeError",
    "Intrinsics",
    "MissingDependencyError",
    "OutputExistsError",
    "RGBDFrame",
    "Segment",
    "SourceError",
    "__version__",
    "camera_from_camera_info",
    "camera_from_dict",
    "davis_kahan_bound",
    "estimate_direction",
    "estimate_hand_direction",
    "get_noise_model",
    "load_camera",
    "points_from_depth",
    "project_points",
    "save_camera",
    "segment_box",
]
