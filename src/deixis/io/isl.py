"""The seed's published data-set formats ("isl", after the authors' lab).

**3D pointing direction set** (as the public reference implementation, ``src/main.cpp`` and
``header/util.h``, reads it)::

    DIR/annot/img{N}.txt         line 1: x y z    a 3D point on the hand (metres)
                                 line 2: dx dy dz the ground-truth direction
                                 line 3: left top right bottom  the hand box (pixels)
    DIR/depth_images/depth{N}.png  16-bit millimetres, distance along the pixel ray
    DIR/rgb_images/rgb{N}.png      640 x 480 colour
    DIR/camera.json                optional: overrides the default camera
    DIR/meta/img{N}.json           optional (written by deixis): person box, human centre,
                                   hand form, distance band, ...

The default camera is the reference's: fx = fy = 525.0, cx = 319.5, cy = 239.5, applied to the
depth image, depth read as range (``z = p / sqrt(x'^2 + y'^2 + 1)``), x right, y down, z forward.

**Pointing-gesture classification set**: folders of hand crops ``DIR/pointing/*`` and
``DIR/non_pointing/*`` (``non-pointing`` and ``nonpointing`` are accepted), optionally inside
``train/``, ``val/`` (or ``validation/``) and ``test/`` split folders.

Example:
    >>> for sample in read_isl("data/isl"):  # doctest: +SKIP
    ...     print(sample.sample_id, sample.direction)
"""

from __future__ import annotations

import json
import logging
import math
import re
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from deixis.camera import Camera, Intrinsics, range_from_z
from deixis.errors import InputError, OutputExistsError
from deixis.frame import Box, RGBDFrame
from deixis.io.cameras import camera_from_dict, load_camera, save_camera
from deixis.io.images import read_color, read_depth
from deixis.io.structured import load_structured
from deixis.validation import finite_number, vec3

__all__ = [
    "ISL_CAMERA",
    "GestureCrop",
    "IslSample",
    "list_isl_ids",
    "read_gesture_set",
    "read_isl",
    "read_isl_sample",
    "write_isl_sample",
]

log = logging.getLogger(__name__)

#: The reference implementation's camera (RGB intrinsics applied to depth, range encoding).
ISL_CAMERA = Camera(Intrinsics(525.0, 525.0, 319.5, 239.5, 640, 480), depth_scale=0.001,
                    depth_encoding="range")

_ANNOT_RE = re.compile(r"^img(\d+)\.txt$")


@dataclass(frozen=True, eq=False)
class IslSample:
    """One sample of the 3D pointing direction set.

    Attributes:
        sample_id: the number N of ``img{N}``.
        frame: the RGB-D frame (depth in metres, the camera's encoding).
        hand_point: (3,) a point on the hand, metres, camera frame.
        direction: (3,) ground-truth unit direction, camera frame.
        hand_box: the annotated hand box.
        meta: what ``meta/img{N}.json`` holds (empty for the seed's own data).
    """

    sample_id: int
    frame: RGBDFrame
    hand_point: np.ndarray
    direction: np.ndarray
    hand_box: Box
    meta: dict[str, Any] = field(default_factory=dict)

    @property
    def person_box(self) -> Box | None:
        b = self.meta.get("person_box")
        return Box.from_xyxy(b) if b is not None else None

    @property
    def human_center(self) -> np.ndarray | None:
        c = self.meta.get("human_center")
        return np.asarray(c, dtype=np.float64) if c is not None else None


def _inside(folder: Path, rel: str) -> Path:
    """``folder / rel``, refusing paths that would leave ``folder``."""
    p = (folder / rel).resolve()
    root = folder.resolve()
    if root != p and root not in p.parents:
        raise InputError(f"path {rel!r} leaves the data-set folder {folder}")
    return p


def _numbers(line: str, count: int, what: str, where: str, lineno: int) -> list[float]:
    parts = line.replace(",", " ").split()
    if len(parts) != count:
        raise InputError(f"{where} line {lineno}: expected {count} numbers ({what}), got {line.strip()!r}")
    try:
        vals = [float(x) for x in parts]
    except ValueError:
        raise InputError(f"{where} line {lineno}: expected {count} numbers ({what}), got {line.strip()!r}") from None
    if not all(math.isfinite(v) for v in vals):
        raise InputError(f"{where} line {lineno}: {what} must be finite, got {line.strip()!r}")
    return vals


def _camera_for(folder: Path, camera: Camera | str | Path | None) -> Camera:
    if isinstance(camera, Camera):
        return camera
    if camera is not None:
        return load_camera(camera)
    cam_file = folder / "camera.json"
    return load_camera(cam_file) if cam_file.is_file() else ISL_CAMERA


def _check_meta(meta: dict[str, Any], where: Path, shape: tuple[int, ...]) -> None:
    """Refuse a meta file whose person box, human centre or time is malformed (at read time, so
    the sample fails alone instead of the run)."""
    from deixis.errors import shown

    b = meta.get("person_box")
    if b is not None:
        ok = (isinstance(b, list) and len(b) == 4
              and all(isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v) for v in b))
        if not ok or not (b[2] > b[0] and b[3] > b[1]):
            raise InputError(f"meta file {where}: person_box must be [x0, y0, x1, y1] with x1 > x0 and "
                             f"y1 > y0, got {shown(b)}")
        if b[2] <= 0 or b[3] <= 0 or b[0] >= shape[1] or b[1] >= shape[0]:
            raise InputError(f"meta file {where}: person_box {shown(b)} is outside the "
                             f"{shape[1]}x{shape[0]} image")
    c = meta.get("human_center")
    if c is not None:
        vec3(c, f"meta file {where}", "human_center", bound_m=None)
    finite_number("t (seconds)", meta.get("t", 0.0), f"meta file {where}")


def list_isl_ids(folder: str | Path) -> list[int]:
    """The sample numbers in ``folder/annot``, sorted.

    Raises:
        InputError: the folder or its ``annot`` sub-folder is missing.
    """
    f = Path(folder)
    if not f.is_dir():
        raise InputError(f"data-set folder {f} does not exist or is not a folder")
    annot = f / "annot"
    if not annot.is_dir():
        raise InputError(f"{f} is not an isl data set: missing the annot/ folder (annot/img{{N}}.txt)")
    seen: dict[int, str] = {}
    for p in sorted(annot.iterdir()):
        m = _ANNOT_RE.match(p.name)
        if not m:
            continue
        n = int(m.group(1))
        if n in seen:
            raise InputError(f"{annot}: {seen[n]} and {p.name} are both sample {n}; rename one "
                             f"(img{{N}} numbers must be unique)")
        seen[n] = p.name
    return sorted(seen)


def read_isl_sample(folder: str | Path, sample_id: int,
                    camera: Camera | str | Path | None = None) -> IslSample:
    """Read sample ``img{sample_id}`` of an isl data set.

    Raises:
        InputError: a missing or malformed file, naming the file and line.
    """
    f = Path(folder)
    cam = _camera_for(f, camera)
    ann = _inside(f, f"annot/img{sample_id}.txt")
    if not ann.is_file():
        raise InputError(f"annotation {ann} does not exist")
    try:
        lines = [ln for ln in ann.read_text(encoding="utf-8").splitlines() if ln.strip()]
    except UnicodeDecodeError:
        raise InputError(f"annotation {ann} is not UTF-8 text") from None
    if len(lines) < 3:
        raise InputError(f"annotation {ann}: expected 3 lines (hand point, direction, box), got {len(lines)}")
    point = np.array(_numbers(lines[0], 3, "hand point x y z", str(ann), 1))
    direction = np.array(_numbers(lines[1], 3, "direction dx dy dz", str(ann), 2))
    box_vals = _numbers(lines[2], 4, "hand box left top right bottom", str(ann), 3)
    norm = float(np.linalg.norm(direction))
    if norm < 1e-9:
        raise InputError(f"annotation {ann} line 2: the direction must not be zero")
    box = Box.from_xyxy(box_vals)
    if box.x1 <= box.x0 or box.y1 <= box.y0:
        raise InputError(f"annotation {ann} line 3: the box needs right > left and bottom > top, got {box_vals}")
    color = read_color(_inside(f, f"rgb_images/rgb{sample_id}.png"))
    depth = read_depth(_inside(f, f"depth_images/depth{sample_id}.png"), cam.depth_scale)
    if depth.shape != color.shape[:2]:
        raise InputError(
            f"sample {sample_id} in {f}: depth is {depth.shape[1]}x{depth.shape[0]} but colour is "
            f"{color.shape[1]}x{color.shape[0]}"
        )
    if cam.intrinsics.shape != depth.shape:
        raise InputError(f"sample {sample_id} in {f}: images are {depth.shape[1]}x{depth.shape[0]} "
                         f"but the camera is {cam.width}x{cam.height}")
    meta: dict[str, Any] = {}
    meta_file = _inside(f, f"meta/img{sample_id}.json")
    if meta_file.is_file():
        meta = load_structured(meta_file, "meta file", fmt="json")
        if not isinstance(meta, dict):
            raise InputError(f"meta file {meta_file}: expected a JSON object")
        _check_meta(meta, meta_file, depth.shape)
    frame = RGBDFrame(color, depth, cam, timestamp=float(meta.get("t", 0.0)), frame_id=str(sample_id))
    return IslSample(sample_id, frame, point, direction / norm, box, meta)


def read_isl(folder: str | Path, camera: Camera | str | Path | None = None,
             skip_bad: bool = False) -> Iterator[IslSample]:
    """Iterate the samples of an isl data set in order of N.

    Args:
        folder: the data-set folder.
        camera: a camera (or file) overriding ``camera.json`` and the default.
        skip_bad: log and skip malformed samples instead of raising (the evaluation harness
            reads sample by sample itself, so that it can count failures).
    """
    f = Path(folder)
    ids = list_isl_ids(f)
    cam = _camera_for(f, camera)
    for i in ids:
        try:
            yield read_isl_sample(f, i, cam)
        except InputError as exc:
            if not skip_bad:
                raise
            log.warning("skipping sample %d: %s", i, exc)


def _write_new(path: Path, overwrite: bool) -> Path:
    if path.exists() and not overwrite:
        raise OutputExistsError(f"{path} exists; pass overwrite=True (--overwrite) to replace it")
    path.parent.mkdir(parents=True, exist_ok=True)
    return path


def write_isl_sample(folder: str | Path, sample_id: int, frame: RGBDFrame, hand_point: np.ndarray,
                     direction: np.ndarray, hand_box: Box, meta: dict[str, Any] | None = None,
                     *, overwrite: bool = False) -> None:
    """Write one sample in the isl layout (depth stored as range in millimetres).

    The frame's depth is converted to the range encoding the reference implementation reads.
    A ``camera.json`` with the frame's intrinsics is written when the camera differs from the
    reference's default.
    """
    f = Path(folder)
    intr = frame.camera.intrinsics
    rng_mm = range_from_z(frame.depth_z, intr) * 1000.0
    depth_png = np.clip(np.round(rng_mm), 0, 65535).astype(np.uint16)
    ann = _write_new(f / "annot" / f"img{sample_id}.txt", overwrite)
    b = hand_box
    d = np.asarray(direction, float)
    p = np.asarray(hand_point, float)
    ann.write_text(
        f"{p[0]:.6f} {p[1]:.6f} {p[2]:.6f}\n{d[0]:.6f} {d[1]:.6f} {d[2]:.6f}\n"
        f"{b.x0} {b.y0} {b.x1} {b.y1}\n"
    )
    cv2.imwrite(str(_write_new(f / "depth_images" / f"depth{sample_id}.png", overwrite)), depth_png)
    cv2.imwrite(str(_write_new(f / "rgb_images" / f"rgb{sample_id}.png", overwrite)),
                cv2.cvtColor(frame.color, cv2.COLOR_RGB2BGR))
    if meta is not None:
        m = _write_new(f / "meta" / f"img{sample_id}.json", overwrite)
        m.write_text(json.dumps(meta, default=lambda o: o.tolist() if hasattr(o, "tolist") else str(o)))
    ref = ISL_CAMERA.intrinsics
    if intr != ref and not (f / "camera.json").exists():
        cam = camera_from_dict({"fx": intr.fx, "fy": intr.fy, "cx": intr.cx, "cy": intr.cy,
                                "width": intr.width, "height": intr.height,
                                "depth_scale": 0.001, "depth_encoding": "range"})
        save_camera(cam, f / "camera.json")


# --------------------------------------------------------------------------------------------
# gesture classification set

_LABEL_DIRS = {"pointing": 1, "non_pointing": 0, "non-pointing": 0, "nonpointing": 0}
_SPLIT_DIRS = {"train": "train", "val": "val", "validation": "val", "test": "test"}
_IMAGE_EXT = {".png", ".jpg", ".jpeg", ".bmp"}


@dataclass(frozen=True)
class GestureCrop:
    """One labelled hand crop: ``label`` 1 = pointing, 0 = not pointing; split name or ''."""

    path: Path
    label: int
    split: str


def read_gesture_set(folder: str | Path) -> list[GestureCrop]:
    """List the crops of a pointing / non-pointing folder data set.

    Raises:
        InputError: no ``pointing`` / ``non_pointing`` folders, or no images in them.
    """
    f = Path(folder)
    if not f.is_dir():
        raise InputError(f"gesture data set {f} does not exist or is not a folder")
    roots: list[tuple[Path, str]] = []
    for child in sorted(p for p in f.iterdir() if p.is_dir()):
        if child.name.lower() in _SPLIT_DIRS:
            roots.append((child, _SPLIT_DIRS[child.name.lower()]))
    if not roots:
        roots = [(f, "")]
    crops: list[GestureCrop] = []
    for root, split in roots:
        for child in sorted(p for p in root.iterdir() if p.is_dir()):
            label = _LABEL_DIRS.get(child.name.lower())
            if label is None:
                continue
            for img in sorted(child.iterdir()):
                if img.suffix.lower() in _IMAGE_EXT and img.is_file():
                    crops.append(GestureCrop(img, label, split))
    if not crops:
        raise InputError(
            f"gesture data set {f}: expected images in pointing/ and non_pointing/ folders "
            f"(optionally under train/, val/, test/)"
        )
    return crops
