"""Camera files: JSON or YAML (the plain form, a ROS ``CameraInfo``-like mapping, or one with
``color`` intrinsics and ``depth2color``, see :func:`deixis.camera.camera_from_dict`).

Example:
    >>> cam = load_camera("camera.json")  # doctest: +SKIP
    >>> save_camera(cam, "camera.yaml")  # doctest: +SKIP
"""

from __future__ import annotations

import json
from pathlib import Path

from deixis.camera import Camera, camera_from_dict, camera_to_dict
from deixis.io.structured import load_structured

__all__ = ["load_camera", "save_camera"]


def load_camera(path: str | Path) -> Camera:
    """Load a camera file (JSON, or YAML when the name ends in .yaml/.yml).

    Example:
        >>> cam = load_camera("camera.json")  # doctest: +SKIP
    """
    p = Path(path)
    data = load_structured(p, "camera file")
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
