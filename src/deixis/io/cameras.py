"""Camera files and their mappings: JSON or YAML, in the plain form (``fx``, ``fy``, ``cx``,
``cy``, ``width``, ``height`` and optional keys), a ROS ``CameraInfo``-like mapping (``k``, ``d``,
...), or either with ``color`` intrinsics and ``depth2color`` for unregistered sensors.

Example:
    >>> cam = load_camera("camera.json")  # doctest: +SKIP
    >>> save_camera(cam, "camera.yaml")  # doctest: +SKIP
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from deixis.camera import DEPTH_ENCODINGS, Camera, Intrinsics, check_transform
from deixis.errors import InputError
from deixis.io.structured import load_structured

__all__ = ["camera_from_camera_info", "camera_from_dict", "camera_to_dict", "load_camera", "save_camera"]


_INTRINSIC_KEYS = {"fx", "fy", "cx", "cy", "width", "height"}
_OPTIONAL_KEYS = {
    "distortion",
    "distortion_model",
    "depth_scale",
    "depth_encoding",
    "cam2world",
    "color",
    "depth2color",
    "name",
    "frame_id",
}
_CAMERA_INFO_KEYS = {"k", "d", "distortion_model", "width", "height", "r", "p", "header",
                     "binning_x", "binning_y", "roi"}


def _intrinsics_from_mapping(d: Mapping[str, Any], where: str) -> Intrinsics:
    missing = sorted(_INTRINSIC_KEYS - set(d))
    if missing:
        raise InputError(
            f"{where}: missing key(s) {missing}; a camera needs fx, fy, cx, cy, width, height"
        )
    dist = d.get("distortion", ())
    if dist is None:
        dist = ()
    if not isinstance(dist, list | tuple | np.ndarray):
        raise InputError(f"{where}: distortion must be a list of numbers, got {dist!r}")
    model = d.get("distortion_model", "plumb_bob")
    if not isinstance(model, str):
        raise InputError(f"{where}: distortion_model must be a string, got {model!r}")
    try:
        return Intrinsics(
            fx=d["fx"], fy=d["fy"], cx=d["cx"], cy=d["cy"], width=d["width"], height=d["height"],
            distortion=tuple(dist), distortion_model=model,
        )
    except InputError as exc:
        raise InputError(str(exc).replace("intrinsics:", f"{where}:", 1)) from None


def camera_from_camera_info(info: Mapping[str, Any], *, depth_scale: float = 0.001,
                            depth_encoding: str = "z", where: str = "CameraInfo") -> Camera:
    """Build a camera from a ROS ``sensor_msgs/CameraInfo``-like mapping.

    Args:
        info: keys ``k`` (or ``K``, 9 numbers row-major), ``d`` (or ``D``), ``width``,
            ``height``, optional ``distortion_model``.
        depth_scale: metres per raw depth unit (CameraInfo does not carry it).
        depth_encoding: ``"z"`` or ``"range"``.
    """
    lower = {str(k).lower(): v for k, v in info.items()}
    if "k" not in lower:
        raise InputError(f"{where}: missing key 'k' (the 9 numbers of the camera matrix)")
    try:
        k = np.asarray(lower["k"], dtype=np.float64).reshape(-1)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{where}: k must be 9 numbers, got {lower['k']!r}") from exc
    if k.size != 9:
        raise InputError(f"{where}: k must be 9 numbers (row-major 3x3), got {k.size}")
    d = {
        "fx": float(k[0]), "fy": float(k[4]), "cx": float(k[2]), "cy": float(k[5]),
        "width": lower.get("width"), "height": lower.get("height"),
        "distortion": list(np.asarray(lower.get("d", []) or [], dtype=np.float64).reshape(-1)),
        "distortion_model": lower.get("distortion_model", "plumb_bob") or "plumb_bob",
    }
    if d["width"] is None or d["height"] is None:
        raise InputError(f"{where}: missing key 'width' or 'height'")
    intr = _intrinsics_from_mapping(d, where)
    return Camera(intr, depth_scale=depth_scale, depth_encoding=depth_encoding)


def camera_from_dict(d: Mapping[str, Any], *, where: str = "camera") -> Camera:
    """Build a :class:`Camera` from the plain mapping users write by hand.

    Accepted forms:

    - flat: ``{"fx", "fy", "cx", "cy", "width", "height"}`` plus optional ``distortion``,
      ``distortion_model``, ``depth_scale`` (metres per unit, default 0.001),
      ``depth_encoding`` (``"z"`` default, or ``"range"``), ``cam2world`` (4x4),
      ``color`` (the colour sensor's intrinsics, same keys) and ``depth2color`` (4x4) for
      unregistered sensors;
    - ROS ``CameraInfo``-like: ``k``/``K``, ``d``/``D``, ``width``, ``height``.

    Raises:
        InputError: a missing or unknown key, or a bad value; the message names the key.
    """
    if not isinstance(d, Mapping):
        raise InputError(f"{where}: a camera must be a mapping of keys, got {type(d).__name__}")
    keys = {str(k) for k in d}
    if "k" in {k.lower() for k in keys} and "fx" not in keys:
        info_keys = {k.lower() for k in keys} - {"depth_scale", "depth_encoding", "cam2world"}
        unknown = sorted(info_keys - _CAMERA_INFO_KEYS)
        if unknown:
            raise InputError(f"{where}: unknown CameraInfo key(s) {unknown}")
        cam = camera_from_camera_info(
            d, depth_scale=d.get("depth_scale", 0.001),
            depth_encoding=d.get("depth_encoding", "z"), where=where,
        )
        if "cam2world" in d:
            cam = replace(cam, cam2world=check_transform("cam2world", d["cam2world"], where))
        return cam
    unknown = sorted(keys - _INTRINSIC_KEYS - _OPTIONAL_KEYS)
    if unknown:
        raise InputError(
            f"{where}: unknown key(s) {unknown}; expected {sorted(_INTRINSIC_KEYS | _OPTIONAL_KEYS)}"
        )
    intr = _intrinsics_from_mapping(d, where)
    color = None
    if d.get("color") is not None:
        if not isinstance(d["color"], Mapping):
            raise InputError(f"{where}: color must be a mapping of intrinsics keys")
        color = _intrinsics_from_mapping(d["color"], f"{where}: color")
    enc = d.get("depth_encoding", "z")
    if enc not in DEPTH_ENCODINGS:
        raise InputError(f"{where}: depth_encoding must be one of {DEPTH_ENCODINGS}, got {enc!r}")
    try:
        return Camera(
            intr,
            depth_scale=d.get("depth_scale", 0.001),
            depth_encoding=enc,
            cam2world=check_transform("cam2world", d.get("cam2world", np.eye(4)), where),
            color_intrinsics=color,
            depth2color=(
                None if d.get("depth2color") is None
                else check_transform("depth2color", d["depth2color"], where)
            ),
        )
    except InputError as exc:
        msg = str(exc)
        raise InputError(msg if msg.startswith(where) else f"{where}: {msg}") from None


def _intrinsics_to_dict(intr: Intrinsics) -> dict[str, Any]:
    out: dict[str, Any] = {
        "fx": intr.fx, "fy": intr.fy, "cx": intr.cx, "cy": intr.cy,
        "width": intr.width, "height": intr.height,
    }
    if intr.distortion:
        out["distortion"] = list(intr.distortion)
        out["distortion_model"] = intr.distortion_model
    return out


def camera_to_dict(camera: Camera) -> dict[str, Any]:
    """The plain mapping :func:`camera_from_dict` reads back."""
    out = _intrinsics_to_dict(camera.intrinsics)
    out["depth_scale"] = camera.depth_scale
    out["depth_encoding"] = camera.depth_encoding
    if not np.allclose(camera.cam2world, np.eye(4)):
        out["cam2world"] = camera.cam2world.tolist()
    if camera.color_intrinsics is not None:
        out["color"] = _intrinsics_to_dict(camera.color_intrinsics)
    if camera.depth2color is not None:
        out["depth2color"] = camera.depth2color.tolist()
    return out



def load_camera(path: str | Path) -> Camera:
    """Load a camera file (JSON, or YAML when the name ends in .yaml/.yml), or an Azure Kinect
    factory ``calibration.json`` (:func:`deixis.io.azure_kinect.load_azure_kinect_calibration`
    with its default modes: NFOV unbinned depth, 720p colour).

    Example:
        >>> cam = load_camera("camera.json")  # doctest: +SKIP
    """
    p = Path(path)
    data = load_structured(p, "camera file")
    if isinstance(data, dict) and "CalibrationInformation" in data:
        # an Azure Kinect factory calibration.json (k4a's form): NFOV unbinned depth, 720p colour
        from deixis.io.azure_kinect import load_azure_kinect_calibration

        return load_azure_kinect_calibration(p)
    return camera_from_dict(data, where=f"camera file {p}")


def save_camera(camera: Camera, path: str | Path) -> Path:
    """Write ``camera`` as JSON (or YAML for .yaml/.yml); returns the path."""
    p = Path(path)
    data = camera_to_dict(camera)
    if p.suffix.lower() in (".yaml", ".yml"):
        import yaml

        p.write_text(yaml.safe_dump(data, sort_keys=False))
    else:
        p.write_text(json.dumps(data, indent=2) + "\n")
    return p
