"""Camera models: intrinsics, depth encodings, back-projection, projection, poses.

Conventions (see CONTRIBUTING.md): the camera frame is OpenCV's (x right, y down, z forward),
metres; ``cam2world`` is a (4, 4) homogeneous transform taking camera-frame points into the world
frame (right-handed, z up, REP 103). Depth images inside deixis are float32 metres with 0 for
"no reading". Two depth encodings exist:

- ``"z"``: the value is the z coordinate of the point (what RealSense, Kinect v2 and Azure Kinect
  deliver);
- ``"range"``: the value is the distance along the pixel's ray (the seed data set's convention:
  ``z = p / sqrt(x'^2 + y'^2 + 1)`` with ``x' = (u - cx) / fx``, ``y' = (v - cy) / fy``).

Camera files and their mappings are read and written in :mod:`deixis.io.cameras`.

Example:
    >>> cam = Camera(Intrinsics(525.0, 525.0, 319.5, 239.5, 640, 480))
    >>> depth = np.full((480, 640), 2.0, np.float32)
    >>> pts, uv = points_from_depth(depth, cam.intrinsics)
    >>> pts.shape
    (307200, 3)
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from deixis.errors import InputError, InputTypeError, shown
from deixis.lens import distorted_pixels
from deixis.validation import finite_number, positive_int, positive_number

__all__ = [
    "DEPTH_ENCODINGS",
    "Camera",
    "Intrinsics",
    "check_transform",
    "backproject",
    "pixel_ray_norms",
    "pixel_rays",
    "points_from_depth",
    "project_points",
    "range_from_z",
    "transform_directions",
    "transform_points",
    "z_from_range",
]

DEPTH_ENCODINGS = ("z", "range")


#: focal lengths and principal points outside these pixel ranges are refused (a focal length of
#: 1e-200 px would pass "> 0" and turn every back-projection into inf/NaN)
FOCAL_RANGE_PX = (1.0, 1e6)
CENTER_LIMIT_PX = 1e6


def _finite_positive(name: str, value: Any, where: str) -> float:
    v = positive_number(name, value, where)
    if name in ("fx", "fy") and not FOCAL_RANGE_PX[0] <= v <= FOCAL_RANGE_PX[1]:
        raise InputError(f"{where}: {name} must be a focal length in {FOCAL_RANGE_PX[0]:g}..{FOCAL_RANGE_PX[1]:g} "
                         f"pixels, got {shown(value)}")
    return v


def _finite(name: str, value: Any, where: str) -> float:
    v = finite_number(name, value, where)
    if name in ("cx", "cy") and abs(v) > CENTER_LIMIT_PX:
        raise InputError(f"{where}: {name} must be within +-{CENTER_LIMIT_PX:g} pixels, got {shown(value)}")
    return v


def _positive_int(name: str, value: Any, where: str) -> int:
    return positive_int(name, value, where, high=100_000)


def check_transform(name: str, matrix: Any, where: str = "camera") -> np.ndarray:
    """Check a (4, 4) rigid transform and return it as float64.

    Args:
        name: what the matrix is called in messages (e.g. ``"cam2world"``).
        matrix: nested lists or an array, shape (4, 4), last row ``[0, 0, 0, 1]``, rotation
            part orthonormal with determinant +1 (tolerance 1e-3).
        where: file or context named in the error message.
    """
    try:
        m = np.asarray(matrix, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{where}: {name} must be a 4x4 matrix of numbers, got {matrix!r}") from exc
    if m.shape != (4, 4):
        raise InputError(f"{where}: {name} must have shape (4, 4), got {m.shape}")
    if not np.all(np.isfinite(m)):
        raise InputError(f"{where}: {name} must contain finite numbers, got {m.tolist()}")
    if not np.allclose(m[3], [0, 0, 0, 1], atol=1e-9):
        raise InputError(f"{where}: {name} last row must be [0, 0, 0, 1], got {m[3].tolist()}")
    r = m[:3, :3]
    if not np.allclose(r @ r.T, np.eye(3), atol=1e-3) or np.linalg.det(r) < 0:
        raise InputError(f"{where}: {name} rotation part must be orthonormal with det +1")
    return m


@dataclass(frozen=True)
class Intrinsics:
    """Pinhole intrinsics of one sensor, in pixels.

    Attributes:
        fx, fy: focal lengths in pixels (> 0).
        cx, cy: principal point in pixels.
        width, height: image size in pixels.
        distortion: lens distortion coefficients in OpenCV order (k1, k2, p1, p2[, k3[, k4, k5,
            k6]]); empty for an undistorted (or rectified) image.
        distortion_model: ``"plumb_bob"`` / ``"rational_polynomial"`` (both OpenCV's model) or
            ``"none"``.
    """

    fx: float
    fy: float
    cx: float
    cy: float
    width: int
    height: int
    distortion: tuple[float, ...] = ()
    distortion_model: str = "plumb_bob"

    def __post_init__(self) -> None:
        where = "intrinsics"
        object.__setattr__(self, "fx", _finite_positive("fx", self.fx, where))
        object.__setattr__(self, "fy", _finite_positive("fy", self.fy, where))
        object.__setattr__(self, "cx", _finite("cx", self.cx, where))
        object.__setattr__(self, "cy", _finite("cy", self.cy, where))
        object.__setattr__(self, "width", _positive_int("width", self.width, where))
        object.__setattr__(self, "height", _positive_int("height", self.height, where))
        dist = tuple(_finite(f"distortion[{i}]", d, where) for i, d in enumerate(self.distortion))
        if len(dist) not in (0, 4, 5, 8, 12, 14):
            raise InputError(
                f"{where}: distortion must have 0, 4, 5, 8, 12 or 14 coefficients (OpenCV order), "
                f"got {len(dist)}"
            )
        if all(d == 0 for d in dist):
            dist = ()
        object.__setattr__(self, "distortion", dist)

    @property
    def K(self) -> np.ndarray:  # noqa: N802 - the usual name of the matrix
        """The (3, 3) camera matrix."""
        return np.array(
            [[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]], dtype=np.float64
        )

    @property
    def shape(self) -> tuple[int, int]:
        """Image shape as (height, width)."""
        return (self.height, self.width)

    def scaled(self, width: int, height: int) -> Intrinsics:
        """The same lens at another resolution (focal lengths and centre scaled)."""
        sx, sy = width / self.width, height / self.height
        return replace(
            self,
            fx=self.fx * sx,
            fy=self.fy * sy,
            cx=(self.cx + 0.5) * sx - 0.5,
            cy=(self.cy + 0.5) * sy - 0.5,
            width=width,
            height=height,
        )


@dataclass(frozen=True, eq=False)
class Camera:
    """A depth camera as deixis uses it.

    Attributes:
        intrinsics: intrinsics of the image the depth is in (after registration, the colour
            image's).
        depth_scale: metres per raw depth unit of the files this camera produces (0.001 for
            millimetre PNGs, 0.000125 for RealSense SR305's 1/8 mm).
        depth_encoding: ``"z"`` or ``"range"`` (see the module docstring).
        cam2world: (4, 4) transform from this camera's frame to the world frame.
        color_intrinsics: intrinsics of the colour sensor when depth is *not* registered to it.
        depth2color: (4, 4) transform from the depth sensor frame to the colour sensor frame
            when they are not registered.
    """

    intrinsics: Intrinsics
    depth_scale: float = 0.001
    depth_encoding: str = "z"
    cam2world: np.ndarray = field(default_factory=lambda: np.eye(4))
    color_intrinsics: Intrinsics | None = None
    depth2color: np.ndarray | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.intrinsics, Intrinsics):
            raise InputTypeError(
                f"camera: intrinsics must be an Intrinsics, got {type(self.intrinsics).__name__}"
            )
        object.__setattr__(
            self, "depth_scale", _finite_positive("depth_scale", self.depth_scale, "camera")
        )
        if self.depth_encoding not in DEPTH_ENCODINGS:
            raise InputError(
                f"camera: depth_encoding must be one of {DEPTH_ENCODINGS}, got {self.depth_encoding!r}"
            )
        object.__setattr__(self, "cam2world", check_transform("cam2world", self.cam2world))
        if self.depth2color is not None:
            object.__setattr__(
                self, "depth2color", check_transform("depth2color", self.depth2color)
            )

    @property
    def width(self) -> int:
        return self.intrinsics.width

    @property
    def height(self) -> int:
        return self.intrinsics.height


# --------------------------------------------------------------------------------------------
# geometry


def pixel_ray_norms(intr: Intrinsics, u: np.ndarray | None = None,
                    v: np.ndarray | None = None) -> np.ndarray:
    """``sqrt(x'^2 + y'^2 + 1)`` per pixel: the factor between range and z.

    Args:
        intr: intrinsics.
        u, v: pixel columns and rows (any equal shape); when omitted, the whole image (H, W).
    """
    if u is None or v is None:
        v, u = np.mgrid[0 : intr.height, 0 : intr.width]
    uu, vv = np.broadcast_arrays(np.asarray(u, np.float64), np.asarray(v, np.float64))
    rays = pixel_rays(np.stack([uu.ravel(), vv.ravel()], axis=1), intr)
    return np.asarray(np.linalg.norm(rays, axis=1).reshape(uu.shape), dtype=np.float64)


def pixel_rays(uv: np.ndarray, intr: Intrinsics, *, undistort: bool = True) -> np.ndarray:
    """Viewing rays ``(x', y', 1)`` of pixels, (N, 2) -> (N, 3) (or (2,) -> (3,)).

    The one back-projection of deixis: with lens distortion (and ``undistort``) the pixels are
    undistorted by OpenCV's model first, so that ``ray * z`` is the camera-frame point at depth z.
    """
    q = np.asarray(uv, dtype=np.float64)
    rays = _rays_by_row(q.reshape(-1, 2), intr, undistort)
    rays[2] = 1.0
    return rays[:, 0] if q.ndim == 1 else np.ascontiguousarray(rays.T)


def _rays_by_row(flat: np.ndarray, intr: Intrinsics, undistort: bool) -> np.ndarray:
    """(3, N) rays of (N, 2) pixels, x' and y' filled (the last row is left to the caller):
    whole rows are several times faster to compute than the columns of an (N, 3) array."""
    out = np.empty((3, len(flat)))
    if intr.distortion and undistort:
        import cv2

        und = cv2.undistortPointsIter(  # type: ignore[call-overload]  # R, P None: normalised output
            np.ascontiguousarray(flat).reshape(-1, 1, 2), intr.K, np.asarray(intr.distortion), None, None,
            (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 20, 1e-6),
        )
        out[:2] = np.asarray(und, dtype=np.float64).reshape(-1, 2).T
    else:
        np.subtract(flat[:, 0], intr.cx, out=out[0])
        out[0] /= intr.fx
        np.subtract(flat[:, 1], intr.cy, out=out[1])
        out[1] /= intr.fy
    return out


def backproject(uv: np.ndarray, z: np.ndarray | float, intr: Intrinsics, *, undistort: bool = True) -> np.ndarray:
    """Camera-frame points (m) of pixels at z depths: :func:`pixel_rays` times z."""
    if isinstance(uv, np.ndarray) and uv.dtype.kind in "iu" and not (intr.distortion and undistort):
        q = uv  # integer pixels convert exactly inside the subtraction: no float copy first
    else:
        q = np.asarray(uv, dtype=np.float64)
    zz = np.asarray(z, dtype=np.float64)
    if q.ndim != 2 or zz.shape not in ((), (len(q),)):  # one pixel, or depths to broadcast
        rays = pixel_rays(q, intr, undistort=undistort)
        return rays * (zz[..., None] if zz.ndim else zz)
    out = _rays_by_row(q, intr, undistort)
    out[0] *= zz
    out[1] *= zz
    out[2] = zz  # 1 * z
    return np.ascontiguousarray(out.T)


def z_from_range(depth_range_m: np.ndarray, intr: Intrinsics) -> np.ndarray:
    """Convert a range image (distance along each pixel's ray) to z depth, (H, W) float32."""
    r = np.asarray(depth_range_m, dtype=np.float32)
    return (r / pixel_ray_norms(intr).astype(np.float32)).astype(np.float32)


def range_from_z(depth_z_m: np.ndarray, intr: Intrinsics) -> np.ndarray:
    """Convert a z-depth image to a range image, (H, W) float32."""
    z = np.asarray(depth_z_m, dtype=np.float32)
    return (z * pixel_ray_norms(intr).astype(np.float32)).astype(np.float32)


def points_from_depth(
    depth_m: np.ndarray,
    intr: Intrinsics,
    *,
    encoding: str = "z",
    box_xyxy: tuple[int, int, int, int] | None = None,
    mask: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Back-project valid depth pixels to 3D points in the camera frame.

    Args:
        depth_m: (H, W) float depth in metres, 0 (or non-finite) where there is no reading.
        intr: intrinsics of the depth image (H, W must match).
        encoding: ``"z"`` or ``"range"``.
        box_xyxy: optional integer pixel box (x0, y0, x1, y1), x1/y1 exclusive; only pixels
            inside it are used.
        mask: optional (H, W) bool mask; only pixels where it is True are used.

    Returns:
        ``points_cam`` (N, 3) float64 metres and ``pixels_uv`` (N, 2) int (column, row).

    Example:
        >>> intr = Intrinsics(500, 500, 2, 2, 4, 4)
        >>> pts, uv = points_from_depth(np.ones((4, 4), np.float32), intr, box_xyxy=(0, 0, 2, 2))
        >>> pts.shape, uv[0].tolist()
        ((4, 3), [0, 0])
    """
    if encoding not in DEPTH_ENCODINGS:
        raise InputError(f"encoding must be one of {DEPTH_ENCODINGS}, got {encoding!r}")
    depth = np.asarray(depth_m)
    if depth.shape != intr.shape:
        raise InputError(f"depth must be (H, W) = {intr.shape} like the camera, got {depth.shape}")
    x0, y0, x1, y1 = (0, 0, intr.width, intr.height) if box_xyxy is None else box_xyxy
    sub = depth[y0:y1, x0:x1]
    valid = np.isfinite(sub) & (sub > 0)
    if mask is not None:
        m = np.asarray(mask, dtype=bool)
        if m.shape != depth.shape:
            raise InputError(f"mask must be (H, W) = {depth.shape}, got {m.shape}")
        valid &= m[y0:y1, x0:x1]
    rows, cols = np.nonzero(valid)
    d = sub[rows, cols].astype(np.float64)
    u = cols + x0
    v = rows + y0
    uv = np.stack([u, v], axis=1)
    rays = pixel_rays(uv.astype(np.float64), intr)
    z = d / np.linalg.norm(rays, axis=1) if encoding == "range" else d
    return rays * z[:, None], uv


def project_points(points_cam: np.ndarray, intr: Intrinsics, *,
                   apply_distortion: bool = True) -> np.ndarray:
    """Project camera-frame points to pixel coordinates.

    Args:
        points_cam: (N, 3) metres, camera frame; points with z <= 0 give NaN pixels.
        intr: intrinsics; when it has distortion and ``apply_distortion``, OpenCV's model is
            applied.

    Returns:
        (N, 2) float64 pixel coordinates (u, v).
    """
    p = np.asarray(points_cam, dtype=np.float64).reshape(-1, 3)
    out = np.full((p.shape[0], 2), np.nan)
    front = p[:, 2] > 0
    if not np.any(front):
        return out
    q = p[front]
    if intr.distortion and apply_distortion and len(intr.distortion) <= 12:
        out[front] = distorted_pixels(q, intr.fx, intr.fy, intr.cx, intr.cy, intr.distortion)
    elif intr.distortion and apply_distortion:  # the tilted-sensor model (14 coefficients)
        import cv2

        uv, _ = cv2.projectPoints(
            q.reshape(-1, 1, 3), np.zeros(3), np.zeros(3), intr.K, np.asarray(intr.distortion)
        )
        out[front] = uv.reshape(-1, 2)
    else:
        out[front, 0] = intr.fx * q[:, 0] / q[:, 2] + intr.cx
        out[front, 1] = intr.fy * q[:, 1] / q[:, 2] + intr.cy
    return out


def transform_points(points: np.ndarray, a2b: np.ndarray) -> np.ndarray:
    """Apply a (4, 4) transform to (N, 3) points (or one (3,) point)."""
    p = np.asarray(points, dtype=np.float64)
    return np.asarray(p @ a2b[:3, :3].T + a2b[:3, 3], dtype=np.float64)


def transform_directions(directions: np.ndarray, a2b: np.ndarray) -> np.ndarray:
    """Rotate (N, 3) directions (or one (3,) direction) by the rotation part of ``a2b``."""
    return np.asarray(np.asarray(directions, dtype=np.float64) @ a2b[:3, :3].T, dtype=np.float64)
