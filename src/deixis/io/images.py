"""Reading colour and depth images from files, converting sensor units to metres once.

Example:
    >>> depth_to_metres(np.array([[1000, 0]], np.uint16), 0.001).tolist()
    [[1.0, 0.0]]
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from deixis.errors import InputError
from deixis.io.image_header import check_image_size, max_pixels
from deixis.io.paths import check_input_file

__all__ = ["DEPTH_RANGE_M", "IMAGE_SUFFIXES", "check_depth_range", "depth_to_metres", "read_color", "read_depth",
           "write_color", "write_depth_png"]

#: the median valid depth (m) any RGB-D camera reads; outside it the file's unit is not what the
#: camera file's depth_scale says (millimetres read as metres, metres as millimetres)
DEPTH_RANGE_M = (0.05, 50.0)

#: file endings the image writers accept
IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff")


def _check_file(path: Path, what: str) -> None:
    check_input_file(path, what, "an image file")
    if path.stat().st_size == 0:
        raise InputError(f"{what} {path} is empty (0 bytes)")
    check_image_size(path, what)


def _decode(path: Path, what: str) -> np.ndarray | None:
    """cv2.imdecode of the file, its failures (cv2.error, MemoryError) as InputError."""
    data = np.fromfile(str(path), dtype=np.uint8)
    try:
        return cv2.imdecode(data, cv2.IMREAD_UNCHANGED)
    except cv2.error as exc:
        msg = str(exc).strip().splitlines()[-1] if str(exc).strip() else "OpenCV error"
        raise InputError(f"{what} {path} could not be decoded ({msg[:160]})") from None
    except MemoryError:
        raise InputError(f"{what} {path} is too large to decode in memory") from None


def read_color(path: str | Path) -> np.ndarray:
    """Read a colour image (PNG, JPEG, ...) as (H, W, 3) uint8 RGB.

    Grayscale files are expanded to 3 channels; an alpha channel is dropped; 16-bit colour is
    scaled to 8 bits.
    """
    p = Path(path)
    _check_file(p, "colour image")
    img = _decode(p, "colour image")
    if img is None:
        raise InputError(f"colour image {p} could not be decoded (truncated or not an image)")
    if img.dtype == np.uint16:
        img = (img >> 8).astype(np.uint8)
    if img.dtype != np.uint8:
        raise InputError(f"colour image {p} must be 8- or 16-bit, got {img.dtype}")
    if img.ndim == 2:
        img = np.repeat(img[:, :, None], 3, axis=2)
    elif img.shape[2] == 4:
        img = cv2.cvtColor(img, cv2.COLOR_BGRA2RGB)
    elif img.shape[2] == 3:
        img = cv2.cvtColor(img, cv2.COLOR_BGR2RGB)
    else:
        raise InputError(f"colour image {p} has {img.shape[2]} channels; expected 1, 3 or 4")
    return np.ascontiguousarray(img)


def depth_to_metres(raw: np.ndarray, depth_scale: float) -> np.ndarray:
    """Convert raw sensor depth to float32 metres: ``raw * depth_scale``; 0 stays "no reading".

    Non-finite and negative values become 0 (no reading).
    """
    if not (np.isfinite(depth_scale) and depth_scale > 0):
        raise InputError(f"depth_scale must be a finite number > 0 (metres per unit), got {depth_scale!r}")
    d = np.asarray(raw).astype(np.float32) * np.float32(depth_scale)
    d[~np.isfinite(d) | (d < 0)] = 0.0
    return d


def check_depth_range(depth_m: np.ndarray, where: str, how: str) -> np.ndarray:
    """``depth_m`` unchanged when its median valid depth lies in :data:`DEPTH_RANGE_M`.

    A depth image in another unit than its reader assumes (metres in a PNG read with
    ``depth_scale`` 0.001, millimetres in a float TIFF, a camera file with ``depth_scale: 1``)
    would give rays a thousand times too short or too long; it is refused, naming the scale used
    (``how``). Images with fewer than 50 valid readings (on a 4-pixel grid) are not judged.

    Raises:
        InputError: the median valid depth is outside :data:`DEPTH_RANGE_M`.
    """
    d = np.asarray(depth_m)
    grid = d[::4, ::4] if d.ndim == 2 and d.size >= 4096 else d
    valid = grid[grid > 0]
    if valid.size < 50:
        return depth_m
    med = float(np.median(valid))
    lo, hi = DEPTH_RANGE_M
    if lo <= med <= hi:
        return depth_m
    hint = ("is the file in metres or the depth_scale too small?" if med < lo else
            "is the file in millimetres (float images are read as metres) or the depth_scale too large?")
    raise InputError(f"{where}: median depth {med:.4g} m ({how}); expected {lo:g}-{hi:g} m from an RGB-D camera: "
                     f"{hint} (depth_scale 0.001 for millimetre PNGs, 0.000125 for the SR305)")


def read_depth(path: str | Path, depth_scale: float = 0.001) -> np.ndarray:
    """Read a depth image as (H, W) float32 metres.

    Args:
        path: a single-channel 16-bit PNG (raw units times ``depth_scale``), a float32 TIFF or
            a ``.npy`` array (taken as metres when float, raw units when integer).
        depth_scale: metres per raw unit for integer images (0.001 for millimetres).

    Raises:
        InputError: the file is missing, not decodable, 8-bit or has several channels, or its
            depth is not in metres after ``depth_scale`` (:func:`check_depth_range`).
    """
    p = Path(path)
    _check_file(p, "depth image")
    where = f"depth image {p}"
    raw_how, float_how = f"raw units x depth_scale {depth_scale:g}", "float values read as metres"
    if p.suffix.lower() == ".npy":
        try:
            raw = np.load(p, allow_pickle=False, mmap_mode="r")  # the header only, no pixels yet
        except (ValueError, OSError) as exc:
            raise InputError(f"depth image {p} is not a plain numpy array ({exc})") from None
        if raw.ndim != 2:
            raise InputError(f"depth image {p} must be (H, W), got shape {raw.shape}")
        if raw.size > max_pixels():
            raise InputError(f"depth image {p} has {raw.size:,} pixels, more than the cap of {max_pixels():,}")
        if not (np.issubdtype(raw.dtype, np.floating) or np.issubdtype(raw.dtype, np.integer)) \
                or raw.dtype == np.float16:
            raise InputError(f"depth image {p} has dtype {raw.dtype}; expected float32/float64 metres or "
                             f"integer raw units")
        raw = np.asarray(raw)
        if np.issubdtype(raw.dtype, np.floating):
            return check_depth_range(depth_to_metres(raw, 1.0), where, float_how)
        return check_depth_range(depth_to_metres(raw, depth_scale), where, raw_how)
    raw = _decode(p, "depth image")
    if raw is None:
        raise InputError(f"depth image {p} could not be decoded (truncated or not an image)")
    if raw.ndim != 2:
        raise InputError(
            f"depth image {p} must have one channel (16-bit grayscale), got {raw.shape[2]} channels"
        )
    if raw.dtype == np.uint8:
        raise InputError(
            f"depth image {p} is 8-bit; expected 16-bit depth (e.g. millimetres) or float32 metres"
        )
    if raw.dtype == np.uint16:
        return check_depth_range(depth_to_metres(raw, depth_scale), where, raw_how)
    if raw.dtype == np.float32:
        return check_depth_range(depth_to_metres(raw, 1.0), where, float_how)
    raise InputError(f"depth image {p} has dtype {raw.dtype}; expected uint16 or float32")


def write_depth_png(path: str | Path, depth_m: np.ndarray, depth_scale: float = 0.001) -> Path:
    """Write float metres as a 16-bit PNG of ``depth / depth_scale`` (clipped to 65535)."""
    p = Path(path)
    raw = np.clip(np.round(np.asarray(depth_m, np.float64) / depth_scale), 0, 65535).astype(np.uint16)
    if not cv2.imwrite(str(p), raw):
        raise InputError(f"could not write depth image {p}")
    return p


def write_color(path: str | Path, rgb: np.ndarray) -> Path:
    """Write an (H, W, 3) uint8 RGB image; raises OutputWriteError when nothing could be written
    (read-only folder, full disk) and InputError for a file ending that is not an image format."""
    from deixis.errors import OutputWriteError

    p = Path(path)
    if p.suffix.lower() not in IMAGE_SUFFIXES:
        raise InputError(f"image output {p} must end in one of {', '.join(IMAGE_SUFFIXES)}")
    if p.is_dir():
        raise InputError(f"image output {p} is a directory; expected a file name")
    try:
        ok = cv2.imwrite(str(p), cv2.cvtColor(np.ascontiguousarray(rgb), cv2.COLOR_RGB2BGR))
    except cv2.error as exc:
        raise OutputWriteError(f"could not write image {p}: {str(exc).strip().splitlines()[-1][:160]}") from None
    if not ok:
        import os

        why = "the folder is not writable" if not os.access(p.parent, os.W_OK) else "disk full or I/O error"
        raise OutputWriteError(f"could not write image {p} ({why})")
    return p
