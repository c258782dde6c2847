"""3D skeletons from other body trackers (Azure Kinect Body Tracking, ZED, motion capture) as
JSON Lines, one frame per line::

    {"t": 12.40, "people": [{"id": 3, "joints": {"right_shoulder": [x, y, z], ...},
                             "target": "C4", "user": "anna"}]}

World frame (REP 103, z up), metres. Joint names are deixis' (see
:mod:`deixis.perception.keypoints`): at least ``nose, left_eye, right_eye, left_shoulder,
right_shoulder, left_elbow, right_elbow, left_wrist, right_wrist, left_index_tip,
right_index_tip``; ``head`` is accepted too. ``target`` (the ground-truth target id) and
``user`` (a calibration profile key) are optional.

Example:
    >>> for frame in read_skeleton_jsonl("skeletons.jsonl"):  # doctest: +SKIP
    ...     print(frame.t, [p.id for p in frame.people])
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from deixis.errors import InputError, shown
from deixis.io.structured import json_loads
from deixis.validation import finite_number, vec3

__all__ = ["SKELETON_JOINTS", "SkeletonFrame", "SkeletonPerson", "read_skeleton_jsonl", "write_skeleton_jsonl"]

SKELETON_JOINTS = (
    "nose", "head", "neck", "left_eye", "right_eye", "left_shoulder", "right_shoulder",
    "left_elbow", "right_elbow", "left_wrist", "right_wrist", "left_index_tip", "right_index_tip",
    "left_index_mcp", "right_index_mcp", "left_hip", "right_hip",
)


@dataclass(frozen=True, eq=False)
class SkeletonPerson:
    id: int | str
    joints: dict[str, np.ndarray]
    target: str | None = None
    user: str | None = None


@dataclass(frozen=True, eq=False)
class SkeletonFrame:
    t: float
    people: tuple[SkeletonPerson, ...] = field(default_factory=tuple)


def read_skeleton_jsonl(path: str | Path, *, strict_joints: bool = True) -> Iterator[SkeletonFrame]:
    """Iterate frames; a malformed line raises :class:`InputError` naming file and line.

    Args:
        strict_joints: unknown joint names are errors (False: they are ignored).
    """
    p = Path(path)
    if p.is_dir():
        raise InputError(f"skeleton file {p} is a directory; expected a JSON Lines file")
    if not p.is_file():
        raise InputError(f"skeleton file {p} does not exist")
    last_t = -math.inf
    with p.open("rb") as fh:
        for lineno, raw in enumerate(fh, start=1):
            try:
                line = raw.decode("utf-8").strip()
            except UnicodeDecodeError:
                raise InputError(f"{p} line {lineno}: not UTF-8 text") from None
            if not line:
                continue
            where = f"{p} line {lineno}"
            obj = json_loads(line, where)
            if not isinstance(obj, dict) or "t" not in obj or "people" not in obj:
                raise InputError(f"{where}: expected an object with 't' (seconds) and 'people'")
            t = finite_number("'t'", obj["t"], where, limit=1e12)  # seconds
            if t < last_t:
                raise InputError(f"{where}: timestamps out of order ({t} after {last_t})")
            last_t = float(t)
            if not isinstance(obj["people"], list):
                raise InputError(f"{where}: 'people' must be a list")
            people = []
            for k, person in enumerate(obj["people"]):
                pw = f"{where} people[{k}]"
                if not isinstance(person, dict) or "joints" not in person:
                    raise InputError(f"{pw}: expected an object with 'joints'")
                joints = person["joints"]
                if not isinstance(joints, dict):
                    raise InputError(f"{pw}: 'joints' must map joint names to [x, y, z]")
                out: dict[str, np.ndarray] = {}
                for name, xyz in joints.items():
                    if name not in SKELETON_JOINTS:
                        if strict_joints:
                            raise InputError(f"{pw}: unknown joint {shown(name)}; known joints: {list(SKELETON_JOINTS)}")
                        continue
                    if xyz is None:
                        continue
                    out[name] = vec3(xyz, pw, f"joint {shown(name)}", bound_m=1e4)
                target = person.get("target")
                for key in ("id", "target", "user"):
                    val = person.get(key)
                    if val is not None and (isinstance(val, bool) or not isinstance(val, str | int)):
                        raise InputError(f"{pw}: {key} must be a string or a whole number, got {shown(val)}")
                people.append(SkeletonPerson(person.get("id", k), out,
                                             None if target is None else str(target), person.get("user")))
            yield SkeletonFrame(float(t), tuple(people))


def write_skeleton_jsonl(path: str | Path, frames: list[SkeletonFrame]) -> Path:
    """Write frames in the format :func:`read_skeleton_jsonl` reads."""
    p = Path(path)
    with p.open("w", encoding="utf-8") as fh:
        for f in frames:
            people = []
            for person in f.people:
                d: dict[str, Any] = {"id": person.id,
                                     "joints": {k: [round(float(x), 5) for x in v] for k, v in person.joints.items()}}
                if person.target is not None:
                    d["target"] = person.target
                if person.user is not None:
                    d["user"] = person.user
                people.append(d)
            fh.write(json.dumps({"t": round(f.t, 6), "people": people}) + "\n")
    return p
