"""Reading an MCAP file whose writer was killed: no footer, maybe a torn last record.

``rosbags`` refuses such a file ("File end magic is invalid"). :func:`recovered_copy` walks the
records from the start, keeps every complete one (so every chunk that was flushed before the crash)
and writes them to a temporary copy closed with an empty summary (``DataEnd`` + ``Footer`` +
magic), which every MCAP reader accepts. The input file is never modified. For ROS tools,
``ros2 bag reindex BAG`` rebuilds a lost ``metadata.yaml``.

Example:
    >>> copy = recovered_copy("crashed/bag_0.mcap", tmp_dir)  # doctest: +SKIP
"""

from __future__ import annotations

import struct
from pathlib import Path

from deixis.errors import InputError

__all__ = ["MAGIC", "needs_recovery", "recovered_copy"]

MAGIC = b"\x89MCAP0\r\n"
_FOOTER, _DATA_END = 0x02, 0x0F


def needs_recovery(path: str | Path) -> bool:
    """True for an ``.mcap`` file that starts like MCAP but does not end with its magic."""
    p = Path(path)
    if p.suffix.lower() != ".mcap" or not p.is_file() or p.stat().st_size < 16:
        return False
    with p.open("rb") as fh:
        head = fh.read(8)
        fh.seek(-8, 2)
        tail = fh.read(8)
    return head == MAGIC and tail != MAGIC


def recovered_copy(path: str | Path, folder: str | Path) -> tuple[Path, int]:
    """A readable copy of a crashed MCAP file in ``folder``: ``(copy, bytes dropped)``."""
    p = Path(path)
    data = p.read_bytes()
    if not data.startswith(MAGIC):
        raise InputError(f"{p} is not an MCAP file (no MCAP magic)")
    pos, end = len(MAGIC), len(MAGIC)
    while pos + 9 <= len(data):
        op = data[pos]
        (length,) = struct.unpack_from("<Q", data, pos + 1)
        nxt = pos + 9 + length
        if nxt > len(data) or op in (_FOOTER, _DATA_END):
            break  # a torn record (the crash) or the start of a summary: stop here
        pos = end = nxt
    if end == len(MAGIC):
        raise InputError(f"{p} holds no complete MCAP record (the writer died before its first flush)")
    out = Path(folder) / p.name
    footer = bytes([_DATA_END]) + struct.pack("<QI", 4, 0)
    footer += bytes([_FOOTER]) + struct.pack("<QQQI", 20, 0, 0, 0) + MAGIC
    out.write_bytes(data[:end] + footer)
    return out, len(data) - end
