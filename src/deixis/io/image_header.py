"""An image's width and height from its header, read before any pixel is decoded.

A 1 MB PNG can claim 20,000 x 20,000 pixels and take gigabytes to decode; reading the header
first lets the readers refuse it at once. The cap is :func:`max_pixels` (50 million by default;
``DEIXIS_MAX_PIXELS`` or ``deixis --max-pixels N`` raises it).

Example:
    >>> image_size_from_bytes(b"\\x89PNG\\r\\n\\x1a\\n" + b"\\0\\0\\0\\rIHDR" + (64).to_bytes(4, "big") + (48).to_bytes(4, "big"))
    (64, 48)
"""

from __future__ import annotations

import os
import struct
from pathlib import Path
from typing import BinaryIO

from deixis.errors import InputError

__all__ = ["DEFAULT_MAX_PIXELS", "check_image_size", "image_size", "image_size_from_bytes", "max_pixels"]

DEFAULT_MAX_PIXELS = 50_000_000
_PNG = b"\x89PNG\r\n\x1a\n"


def max_pixels() -> int:
    """The pixel cap: ``DEIXIS_MAX_PIXELS`` when set to a positive whole number, else 50 million."""
    raw = os.environ.get("DEIXIS_MAX_PIXELS", "")
    try:
        n = int(raw)
    except ValueError:
        return DEFAULT_MAX_PIXELS
    return n if n > 0 else DEFAULT_MAX_PIXELS


def _jpeg_size(fh: BinaryIO) -> tuple[int, int] | None:
    fh.seek(2)
    while True:
        b = fh.read(1)
        while b and b != b"\xff":
            b = fh.read(1)
        while b == b"\xff":
            b = fh.read(1)
        if not b:
            return None
        marker = b[0]
        if marker in (0xD8, 0x01) or 0xD0 <= marker <= 0xD7:
            continue
        seg = fh.read(2)
        if len(seg) < 2:
            return None
        length = struct.unpack(">H", seg)[0]
        if 0xC0 <= marker <= 0xCF and marker not in (0xC4, 0xC8, 0xCC):
            data = fh.read(5)
            if len(data) < 5:
                return None
            h, w = struct.unpack(">HH", data[1:5])
            return w, h
        if length < 2:
            return None
        fh.seek(length - 2, os.SEEK_CUR)


def _tiff_size(fh: BinaryIO, head: bytes) -> tuple[int, int] | None:
    order = "<" if head[:2] == b"II" else ">"
    if struct.unpack(order + "H", head[2:4])[0] != 42:
        return None
    fh.seek(struct.unpack(order + "I", head[4:8])[0])
    raw = fh.read(2)
    if len(raw) < 2:
        return None
    n = struct.unpack(order + "H", raw)[0]
    dims: dict[int, int] = {}
    for _ in range(min(n, 4096)):
        e = fh.read(12)
        if len(e) < 12:
            break
        tag, kind = struct.unpack(order + "HH", e[:4])
        if tag in (256, 257):
            dims[tag] = struct.unpack(order + ("H" if kind == 3 else "I"), e[8:10] if kind == 3 else e[8:12])[0]
    return (dims[256], dims[257]) if 256 in dims and 257 in dims else None


def image_size(path: str | Path) -> tuple[int, int] | None:
    """(width, height) from the header of a PNG, JPEG, BMP or TIFF file; None for other formats."""
    with Path(path).open("rb") as fh:
        head = fh.read(32)
        if head.startswith(_PNG):
            return image_size_from_bytes(head)
        if head[:2] == b"\xff\xd8":
            return _jpeg_size(fh)
        if head[:2] == b"BM" and len(head) >= 26:
            w, h = struct.unpack("<ii", head[18:26])
            return abs(w), abs(h)
        if head[:4] in (b"II*\x00", b"MM\x00*"):
            return _tiff_size(fh, head)
    return None


def image_size_from_bytes(head: bytes) -> tuple[int, int] | None:
    """(width, height) of a PNG from its first 24 bytes; None if it is not a PNG."""
    if head.startswith(_PNG) and len(head) >= 24 and head[12:16] == b"IHDR":
        w, h = struct.unpack(">II", head[16:24])
        return w, h
    return None


def check_image_size(path: str | Path, what: str) -> None:
    """Refuse an image whose header claims more than :func:`max_pixels` pixels (or zero)."""
    try:
        size = image_size(path)
    except (OSError, struct.error):
        return  # unreadable headers are left to the decoder, which reports them
    if size is None:
        return
    w, h = size
    cap = max_pixels()
    if w <= 0 or h <= 0:
        raise InputError(f"{what} {path}: its header claims {w} x {h} pixels")
    if w * h > cap:
        raise InputError(f"{what} {path}: its header claims {w} x {h} = {w * h:,} pixels, more than the cap of "
                         f"{cap:,} (raise it with --max-pixels or DEIXIS_MAX_PIXELS)")
