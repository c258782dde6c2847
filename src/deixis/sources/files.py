"""Sources from files: image-folder sequences and the seed's data-set layout.

**Image folders**::

    DIR/color/<name>.png|jpg     colour frames
    DIR/depth/<name>.png|npy     depth frames (16-bit in the camera's depth_scale, or metres)
    DIR/camera.json|yaml         the camera (or camera=...)
    DIR/timestamps.txt           optional: "<name> <seconds>" per line

Frames pair by name (file stem); sorted by name. Timestamps come from ``timestamps.txt``, else
from a number in the name (``frame_000123_1699999999.123456`` takes the last number with a
decimal point, else the index at ``fps``). A frame that cannot be read is an error item; the
run goes on. File names are read inside the folder only: ``camera.json`` and frames that are
symbolic links leading outside the folder are refused unless ``follow_symlinks=True``.

Example:
    >>> for item in ImageFolderSource("recording/"):  # doctest: +SKIP
    ...     print(item.index, item.timestamp, item.frame is not None)
"""

from __future__ import annotations

import logging
import math
import re
from collections.abc import Iterator
from pathlib import Path

import cv2

from deixis.camera import Camera
from deixis.errors import DeixisError, InputError, shown
from deixis.frame import RGBDFrame
from deixis.io.cameras import load_camera
from deixis.io.images import read_color, read_depth
from deixis.io.paths import check_inside
from deixis.registration import registered_for
from deixis.sources.base import FrameSource, SourceItem

__all__ = ["ImageFolderSource", "IslSource"]

log = logging.getLogger(__name__)

_COLOR_EXT = {".png", ".jpg", ".jpeg", ".bmp"}
_DEPTH_EXT = {".png", ".npy", ".tif", ".tiff"}
_TS_RE = re.compile(r"(\d+\.\d+)")
#: what reading one frame may raise: the frame becomes an error item and the run goes on
_READ_ERRORS = (DeixisError, ValueError, OSError, MemoryError, OverflowError, cv2.error)


class _FolderSource(FrameSource):
    """A finite folder read item by item from ``start``; one unreadable item is counted, skipped.

    Subclasses give ``_keys`` (one per item, in order), ``_read(k)`` (the item at position k,
    raising one of ``_READ_ERRORS`` when it cannot be read) and ``_unreadable(k, exc)``.
    """

    start: int = 0

    def _keys(self) -> list[object]:
        raise NotImplementedError

    def _read(self, k: int) -> SourceItem:
        raise NotImplementedError

    def _unreadable(self, k: int, exc: Exception) -> SourceItem:
        raise NotImplementedError

    @property
    def length(self) -> int:
        return len(self._keys()) - self.start

    def __iter__(self) -> Iterator[SourceItem]:
        for k in range(self.start, len(self._keys())):
            try:
                item = self._read(k)
            except _READ_ERRORS as exc:
                item = self._unreadable(k, exc)
            yield item


class ImageFolderSource(_FolderSource):
    """A recorded sequence of colour and depth images (see the module docstring)."""

    name = "folder"

    def __init__(self, folder: str | Path, camera: Camera | str | Path | None = None, fps: float = 30.0,
                 start: int = 0, follow_symlinks: bool = False) -> None:
        self.folder = Path(folder)
        if not self.folder.exists():
            raise InputError(f"image folder {self.folder} does not exist")
        if not self.folder.is_dir():
            raise InputError(f"image folder {self.folder} is a file; expected a folder with color/ and depth/")
        self.follow_symlinks = follow_symlinks
        cdir, ddir = self.folder / "color", self.folder / "depth"
        if not cdir.is_dir() or not ddir.is_dir():
            raise InputError(f"image folder {self.folder}: expected color/ and depth/ sub-folders")
        if isinstance(camera, Camera):
            self.camera = camera
        elif camera is not None:
            self.camera = load_camera(camera)
        else:
            cam = next((self.folder / n for n in ("camera.json", "camera.yaml", "camera.yml")
                        if (self.folder / n).is_file()), None)
            if cam is None:
                raise InputError(f"image folder {self.folder}: no camera.json (or pass camera=...)")
            check_inside(cam, self.folder, "camera file", follow_symlinks)
            self.camera = load_camera(cam)
        colors = {p.stem: p for p in sorted(cdir.iterdir()) if p.suffix.lower() in _COLOR_EXT}
        depths = {p.stem: p for p in sorted(ddir.iterdir()) if p.suffix.lower() in _DEPTH_EXT}
        names = sorted(set(colors) & set(depths))
        if not names:
            raise InputError(f"image folder {self.folder}: no colour and depth images with matching names")
        unpaired = sorted(set(colors) ^ set(depths))
        if unpaired:
            log.warning("%d images without a partner are skipped (e.g. %s)", len(unpaired), unpaired[0])
        self.names = names
        self.colors, self.depths = colors, depths
        self.fps = fps
        self.start = start
        self.timestamps = self._timestamps()

    def _timestamps(self) -> list[float]:
        f = self.folder / "timestamps.txt"
        if f.is_file():
            table: dict[str, float] = {}
            for lineno, line in enumerate(f.read_text(encoding="utf-8").splitlines(), start=1):
                if not line.strip() or line.startswith("#"):
                    continue
                parts = line.split()
                try:
                    value = float(parts[1])
                except (IndexError, ValueError):
                    raise InputError(f"{f} line {lineno}: expected '<name> <seconds>', got {shown(line)}") from None
                if not math.isfinite(value) or abs(value) > 1e12:
                    raise InputError(f"{f} line {lineno}: the timestamp must be a finite number of seconds, "
                                     f"got {shown(parts[1])}")
                table[parts[0]] = value
            missing = [n for n in self.names if n not in table]
            if missing:
                raise InputError(f"{f}: no timestamp for {missing[0]} (and {len(missing) - 1} more)")
            ts = [table[n] for n in self.names]
        else:
            ts = []
            for i, n in enumerate(self.names):
                m = _TS_RE.findall(n)
                ts.append(float(m[-1]) if m else i / self.fps)
        for a, b in zip(ts, ts[1:], strict=False):
            if b < a:
                raise InputError(f"image folder {self.folder}: timestamps out of order ({b} after {a})")
        return ts

    def _keys(self) -> list[object]:
        return list(self.names)

    def _read(self, i: int) -> SourceItem:
        name = self.names[i]
        check_inside(self.colors[name], self.folder, "colour image", self.follow_symlinks)
        check_inside(self.depths[name], self.folder, "depth image", self.follow_symlinks)
        color = read_color(self.colors[name])
        depth = read_depth(self.depths[name], self.camera.depth_scale)
        # an unregistered sensor's depth (Azure Kinect, a camera file with depth2color) is
        # mapped into the colour image; the frame is then in the colour camera
        depth, camera = registered_for(color.shape, depth, self.camera)
        frame = RGBDFrame(color, depth, camera, self.timestamps[i], name)
        return SourceItem(i, self.timestamps[i], frame, meta={"name": name})

    def _unreadable(self, i: int, exc: Exception) -> SourceItem:
        # one bad frame (unreadable, a header bomb, a symlink out) is counted and skipped
        name = self.names[i]
        return SourceItem(i, self.timestamps[i], None, f"{name}: {exc}", meta={"name": name})


class IslSource(_FolderSource):
    """The seed's data-set layout as a sequence (one item per sample, annotated hand boxes).

    Its samples are unrelated stills, not video: ``stills`` is True, and consumers that track
    over time (episodes) treat each sample on its own.
    """

    name = "isl"
    stills = True

    def __init__(self, folder: str | Path, camera: Camera | str | Path | None = None, fps: float = 30.0,
                 start: int = 0) -> None:
        from deixis.io.isl import list_isl_ids

        self.folder = Path(folder)
        self.ids = list_isl_ids(self.folder)
        if not self.ids:
            raise InputError(f"{self.folder}: the annot/ folder holds no img{{N}}.txt")
        self.camera = camera
        self.fps = fps
        self.start = start

    def _keys(self) -> list[object]:
        return list(self.ids)

    def _read(self, k: int) -> SourceItem:
        from deixis.io.isl import read_isl_sample
        from deixis.perception.gesture import GestureResult
        from deixis.perception.types import Detections, HandDetection, PersonDetection

        i, t = self.ids[k], k / self.fps
        s = read_isl_sample(self.folder, i, self.camera)
        frame = RGBDFrame(s.frame.color, s.frame.depth, s.frame.camera, t, str(i))
        # the annotated pointing hand (and person) as detections, as the seed's evaluation uses
        people = (PersonDetection(s.person_box, 1.0),) if s.person_box is not None else ()
        arm = s.meta.get("arm", "unknown")
        det = Detections((HandDetection(s.hand_box, 1.0, arm, person=0 if people else None),), people)
        return SourceItem(k, t, frame, detections=det, gestures=(GestureResult("pointing", 1.0),),
                          meta={"sample": i, "hand_box": s.hand_box, "direction": s.direction.tolist(),
                                "person_box": s.person_box})

    def _unreadable(self, k: int, exc: Exception) -> SourceItem:
        return SourceItem(k, k / self.fps, None, f"sample {self.ids[k]}: {exc}")
