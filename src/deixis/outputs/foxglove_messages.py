"""Foxglove messages of pipeline results: topics, schemas and message building (pure).

Each builder takes ``m``, the ``foxglove.messages`` module, so this module imports no SDK
itself: :func:`camera_messages` (``world`` -> ``camera`` transform and calibration),
:func:`image_message` (the overlay as JPEG), :func:`point_cloud` (depth pixels in the world
frame, coloured from the image) and :func:`scene_update` (rays, hits, planes and targets
coloured by probability). :class:`deixis.outputs.foxglove.FoxgloveSink` logs them.

Example:
    >>> ns(1.5), heat(0.0)[:3]
    (1500000000, (0.55, 0.55, 0.55))
"""

from __future__ import annotations

import math
from typing import Any

import cv2
import numpy as np

from deixis.camera import points_from_depth, transform_points
from deixis.errors import DeixisError
from deixis.frame import RGBDFrame
from deixis.outputs.base import finite_vec3
from deixis.pipeline.types import PointingRay
from deixis.targets import Scene
from deixis.viz.overlay import draw_box, draw_direction

__all__ = [
    "CAMERA_FRAME",
    "EVENT_SCHEMA",
    "TOPICS",
    "WORLD_FRAME",
    "camera_messages",
    "heat",
    "image_message",
    "ns",
    "point_cloud",
    "quat_from_matrix",
    "scene_update",
]

#: Topic of each kind of message the sink publishes.
TOPICS: dict[str, str] = {
    "events": "/deixis/events",
    "image": "/deixis/image",
    "scene": "/deixis/scene",
    "points": "/deixis/points",
    "tf": "/tf",
    "camera_info": "/deixis/camera_info",
}

WORLD_FRAME = "world"
CAMERA_FRAME = "camera"
RAY_LENGTH_M = 2.0
PLANE_EXTENT_M = 8.0

EVENT_SCHEMA: dict[str, Any] = {
    "title": "deixis.Event",
    "type": "object",
    "properties": {
        "event": {"type": "string",
                  "description": "episode_started, episode_updated, episode_ended or heartbeat"},
        "t": {"type": "number", "description": "seconds"},
        "frame": {"type": "integer"},
    },
    "required": ["event", "t", "frame"],
}

_GREY = (0.55, 0.55, 0.55)
_HOT = (1.0, 0.35, 0.05)
_RAY_COLOURS = {"fused": (1.0, 0.15, 0.15), "hand_geometry": (0.2, 0.5, 1.0),
                "shoulder_wrist": (0.2, 0.85, 0.3), "eye_fingertip": (0.95, 0.8, 0.1)}


def ns(t: float) -> int | None:
    """Seconds to integer nanoseconds (None for a non-finite time: the SDK then uses now)."""
    try:
        v = float(t)
    except (TypeError, ValueError):
        return None
    return max(round(v * 1e9), 0) if math.isfinite(v) else None


def quat_from_matrix(r: np.ndarray) -> tuple[float, float, float, float]:
    """(x, y, z, w) unit quaternion of a (3, 3) rotation matrix (``scipy.spatial.transform``)."""
    from scipy.spatial.transform import Rotation

    q = Rotation.from_matrix(np.asarray(r, dtype=np.float64)).as_quat()
    return (float(q[0]), float(q[1]), float(q[2]), float(q[3]))


def _frame_with_x(d: np.ndarray) -> np.ndarray:
    """A (3, 3) rotation whose first column is the unit vector ``d`` (arrows point along +x)."""
    x = np.asarray(d, dtype=np.float64)
    x = x / np.linalg.norm(x)
    helper = np.array([0.0, 0.0, 1.0]) if abs(x[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    y = np.cross(helper, x)
    y /= np.linalg.norm(y)
    return np.stack([x, y, np.cross(x, y)], axis=1)


def heat(p: float) -> tuple[float, float, float, float]:
    """RGBA for a probability: grey at 0, orange at 1."""
    p = min(max(float(p), 0.0), 1.0) if math.isfinite(p) else 0.0
    rgb = tuple(g + (h - g) * p for g, h in zip(_GREY, _HOT, strict=True))
    return (rgb[0], rgb[1], rgb[2], 0.6 + 0.35 * p)


def _max_probabilities(rays: tuple[PointingRay, ...], scene: Scene) -> dict[str, float]:
    """Per target id, the largest probability any ray gives it (0 when none does)."""
    out = {t.id: 0.0 for t in scene.targets}
    for ray in rays:
        for tid, p in (ray.probabilities or {}).items():
            if tid in out and math.isfinite(p):
                out[tid] = max(out[tid], float(p))
    return out


def _overlay_jpeg(frame: RGBDFrame, rays: tuple[PointingRay, ...], quality: int = 85) -> bytes:
    """The colour image with hand boxes and projected rays, JPEG-encoded."""
    img = frame.color.copy()
    intr = frame.camera.intrinsics
    for ray in rays:
        if ray.hand_box is not None:
            label = ray.target or ray.arm
            draw_box(img, ray.hand_box, (40, 255, 40), label)
        o, d = finite_vec3(ray.origin_cam), finite_vec3(ray.direction_cam)
        if o is not None and d is not None and np.linalg.norm(d) > 0:
            draw_direction(img, intr, o, d)
    ok, buf = cv2.imencode(".jpg", cv2.cvtColor(img, cv2.COLOR_RGB2BGR),
                           [cv2.IMWRITE_JPEG_QUALITY, quality])
    if not ok:
        raise DeixisError(f"OpenCV could not JPEG-encode an image of shape {img.shape}")
    return buf.tobytes()


_POINT_DTYPE = np.dtype([("x", "<f4"), ("y", "<f4"), ("z", "<f4"),
                         ("red", "u1"), ("green", "u1"), ("blue", "u1"), ("alpha", "u1")])


def _field_offsets(dtype: np.dtype[np.void]) -> tuple[tuple[str, int], ...]:
    """``(name, byte offset)`` of each field of a structured dtype, in order."""
    if dtype.names is None or dtype.fields is None:
        raise TypeError(f"expected a structured dtype with named fields, got {dtype}")
    return tuple((n, int(dtype.fields[n][1])) for n in dtype.names)


#: (name, byte offset) of the packed point record's fields.
_POINT_FIELDS = _field_offsets(_POINT_DTYPE)


def _world_points(frame: RGBDFrame, stride: int) -> np.ndarray:
    """Every ``stride``-th valid depth pixel as a packed (N,) record array in the world frame."""
    cam = frame.camera
    mask = np.zeros(frame.depth.shape, dtype=bool)
    mask[::stride, ::stride] = True
    pts_cam, uv = points_from_depth(frame.depth, cam.intrinsics, encoding=cam.depth_encoding,
                                    mask=mask)
    pts = transform_points(pts_cam, cam.cam2world)
    rec = np.empty(len(pts), dtype=_POINT_DTYPE)
    rec["x"], rec["y"], rec["z"] = pts[:, 0], pts[:, 1], pts[:, 2]
    rgb = frame.color[uv[:, 1], uv[:, 0]]
    rec["red"], rec["green"], rec["blue"] = rgb[:, 0], rgb[:, 1], rgb[:, 2]
    rec["alpha"] = 255
    return rec


def _stamp(m: Any, t_ns: int | None) -> Any:
    if t_ns is None:
        return m.Timestamp.now()
    return m.Timestamp(t_ns // 1_000_000_000, t_ns % 1_000_000_000)


def _pose(m: Any, position: np.ndarray, rotation: np.ndarray | None = None) -> Any:
    x, y, z, w = (0.0, 0.0, 0.0, 1.0) if rotation is None else quat_from_matrix(rotation)
    px, py, pz = (float(v) for v in position)
    return m.Pose(position=m.Vector3(x=px, y=py, z=pz), orientation=m.Quaternion(x=x, y=y, z=z, w=w))


def _color(m: Any, rgba: tuple[float, ...]) -> Any:
    return m.Color(r=rgba[0], g=rgba[1], b=rgba[2], a=rgba[3] if len(rgba) > 3 else 1.0)


def camera_messages(m: Any, frame: RGBDFrame, t_ns: int | None) -> tuple[Any, Any]:
    """The ``world`` -> ``camera`` ``FrameTransform`` (``cam2world``) and the ``CameraCalibration``."""
    cam, intr = frame.camera, frame.camera.intrinsics
    stamp = _stamp(m, t_ns)
    x, y, z, w = quat_from_matrix(cam.cam2world[:3, :3])
    tx, ty, tz = (float(v) for v in cam.cam2world[:3, 3])
    tf = m.FrameTransform(
        timestamp=stamp, parent_frame_id=WORLD_FRAME, child_frame_id=CAMERA_FRAME,
        translation=m.Vector3(x=tx, y=ty, z=tz), rotation=m.Quaternion(x=x, y=y, z=z, w=w),
    )
    dist = list(intr.distortion) or [0.0] * 5
    model = "rational_polynomial" if len(dist) > 5 else "plumb_bob"
    k = intr.K
    p = np.zeros((3, 4))
    p[:, :3] = k
    info = m.CameraCalibration(
        timestamp=stamp, frame_id=CAMERA_FRAME, width=intr.width, height=intr.height,
        distortion_model=model, D=[float(v) for v in dist], K=k.reshape(-1).tolist(),
        R=np.eye(3).reshape(-1).tolist(), P=p.reshape(-1).tolist(),
    )
    return tf, info


def image_message(m: Any, frame: RGBDFrame, rays: tuple[PointingRay, ...], t_ns: int | None) -> Any:
    """The colour image with hand boxes and rays as a JPEG ``CompressedImage``."""
    return m.CompressedImage(timestamp=_stamp(m, t_ns), frame_id=CAMERA_FRAME,
                             data=_overlay_jpeg(frame, rays), format="jpeg")


def point_cloud(m: Any, frame: RGBDFrame, stride: int, t_ns: int | None) -> Any:
    """Every ``stride``-th depth pixel as a coloured ``PointCloud`` in the world frame."""
    rec = _world_points(frame, stride)
    num = m.PackedElementFieldNumericType
    fields = [m.PackedElementField(name=n, offset=offset,
                                   type=num.Float32 if n in ("x", "y", "z") else num.Uint8)
              for n, offset in _POINT_FIELDS]
    return m.PointCloud(timestamp=_stamp(m, t_ns), frame_id=WORLD_FRAME, pose=_pose(m, np.zeros(3)),
                        point_stride=_POINT_DTYPE.itemsize, fields=fields, data=rec.tobytes())


def scene_update(m: Any, rays: tuple[PointingRay, ...], scene: Scene | None, t_ns: int | None) -> Any:
    """A ``SceneUpdate``: an arrow per ray, a sphere per hit, and the scene's planes and targets."""
    stamp = _stamp(m, t_ns)
    arrows, hits = [], []
    for ray in rays:
        o, d = finite_vec3(ray.origin), finite_vec3(ray.direction)
        if o is None or d is None or np.linalg.norm(d) == 0:
            continue
        colour = _RAY_COLOURS.get(ray.model, (1.0, 0.5, 0.0))
        head = 0.15
        arrows.append(m.ArrowPrimitive(
            pose=_pose(m, o, _frame_with_x(d)), shaft_length=RAY_LENGTH_M - head,
            shaft_diameter=0.02, head_length=head, head_diameter=0.06, color=_color(m, colour)))
        h = finite_vec3(ray.hit)
        if h is not None:
            hits.append(m.SpherePrimitive(pose=_pose(m, h), size=m.Vector3(x=0.08, y=0.08, z=0.08),
                                          color=_color(m, (1.0, 1.0, 0.2, 0.95))))
    entities = [
        m.SceneEntity(timestamp=stamp, frame_id=WORLD_FRAME, id="rays", arrows=arrows),
        m.SceneEntity(timestamp=stamp, frame_id=WORLD_FRAME, id="hits", spheres=hits),
    ]
    if scene is not None:
        entities += _scene_entities(m, rays, scene, stamp)
    return m.SceneUpdate(entities=entities)


def _scene_entities(m: Any, rays: tuple[PointingRay, ...], scene: Scene, stamp: Any) -> list[Any]:
    slabs = []
    for pl in scene.planes:
        u, v = pl.axes
        slabs.append(m.CubePrimitive(
            pose=_pose(m, pl.point, np.stack([u, v, pl.normal], axis=1)),
            size=m.Vector3(x=PLANE_EXTENT_M, y=PLANE_EXTENT_M, z=0.005),
            color=_color(m, (0.7, 0.7, 0.75, 0.15))))
    probs = _max_probabilities(rays, scene)
    cubes, spheres, texts = [], [], []
    for t in scene.targets:
        colour = _color(m, heat(probs[t.id]))
        if t.plane is not None and t.size is not None:
            pl = scene.plane(t.plane)
            u, v = pl.axes
            cubes.append(m.CubePrimitive(
                pose=_pose(m, t.center, np.stack([u, v, pl.normal], axis=1)),
                size=m.Vector3(x=t.size[0], y=t.size[1], z=0.01), color=colour))
        else:
            spheres.append(m.SpherePrimitive(pose=_pose(m, t.center), size=m.Vector3(x=0.1, y=0.1, z=0.1),
                                             color=colour))
        texts.append(m.TextPrimitive(
            pose=_pose(m, t.center), billboard=True, font_size=14.0, scale_invariant=True,
            color=_color(m, (1.0, 1.0, 1.0, 1.0)), text=f"{t.id} {probs[t.id]:.2f}"))
    return [
        m.SceneEntity(timestamp=stamp, frame_id=WORLD_FRAME, id="planes", cubes=slabs),
        m.SceneEntity(timestamp=stamp, frame_id=WORLD_FRAME, id="targets", cubes=cubes,
                      spheres=spheres, texts=texts),
    ]
