"""Records the pipeline produces per frame: rays, events, the frame result."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from deixis.frame import RGBDFrame

if TYPE_CHECKING:
    from deixis.lift import Skeleton3D
    from deixis.perception.types import PersonDetection
    from deixis.pointing import HandReport
    from deixis.recognition import ArmState

__all__ = ["Event", "FrameResult", "PointingRay"]


def _vec(a: np.ndarray | None, nd: int = 5) -> list[float] | None:
    return None if a is None else [round(float(x), nd) for x in a]


@dataclass(frozen=True, eq=False)
class PointingRay:
    """One pointing ray of this frame (world frame, REP 103) and what it refers to.

    Attributes:
        person: track id of the person (or -1 when the hand has no person).
        arm: ``left`` / ``right`` / ``unknown``.
        model: ray model (``hand_geometry``, ``shoulder_wrist``, ``fused``, ...).
        origin, direction: (3,) world frame; direction unit.
        sigma_rad: angular uncertainty.
        hit, plane, target, probabilities: the scene resolution (None without a scene).
        hand_box: (x0, y0, x1, y1) of the hand in the image, when a hand gave the ray.
        origin_cam, direction_cam: the same ray in the camera frame (for overlays).
    """

    person: int
    arm: str
    model: str
    origin: np.ndarray
    direction: np.ndarray
    sigma_rad: float
    hit: np.ndarray | None = None
    plane: str | None = None
    target: str | None = None
    probabilities: dict[str, float] = field(default_factory=dict)
    hand_box: tuple[int, int, int, int] | None = None
    origin_cam: np.ndarray | None = None
    direction_cam: np.ndarray | None = None

    def to_dict(self) -> dict[str, Any]:
        return {"person": self.person, "arm": self.arm, "ray_model": self.model,
                "origin": _vec(self.origin), "direction": _vec(self.direction, 6),
                "sigma_deg": round(float(np.degrees(self.sigma_rad)), 3), "hit": _vec(self.hit),
                "plane": self.plane, "target": self.target,
                "probabilities": {k: round(v, 5) for k, v in self.probabilities.items()},
                "hand_box": list(self.hand_box) if self.hand_box else None}


@dataclass(frozen=True, eq=False)
class Event:
    """A pointing event, or a heartbeat.

    ``kind``: ``episode_started``, ``episode_updated``, ``episode_ended`` or ``heartbeat``.
    Episode events carry the episode's id, person, arm and ray (the running smoothed one while
    it lasts, the stabilised one when it ends) and its resolution; a heartbeat carries the
    frame's status (people seen, arms pointing, frames dropped so far).
    """

    kind: str
    t: float
    frame_index: int
    data: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        return {"event": self.kind, "t": round(self.t, 6), "frame": self.frame_index, **self.data}


@dataclass(frozen=True, eq=False)
class FrameResult:
    """Everything the pipeline produced for one frame (``frame`` None for a dropped frame)."""

    index: int
    timestamp: float
    frame: RGBDFrame | None
    hands: tuple[HandReport, ...] = ()
    people: tuple[PersonDetection, ...] = ()
    skeletons: dict[int, Skeleton3D] = field(default_factory=dict)
    rays: tuple[PointingRay, ...] = ()
    events: tuple[Event, ...] = ()
    timing_ms: dict[str, float] = field(default_factory=dict)
    error: str = ""
    meta: dict[str, Any] = field(default_factory=dict)
    #: the arm decisions of this frame
    arms: tuple[ArmState, ...] = ()
    #: track id of each entry of ``people``
    person_ids: tuple[int, ...] = ()
