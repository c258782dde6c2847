"""Records the pipeline produces per frame: rays, episode records, heartbeats, events, the frame
result. They hold full-precision values; JSON (with its rounding) is made in
:mod:`deixis.outputs.records`."""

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

__all__ = ["EpisodeRecord", "Event", "FrameResult", "Heartbeat", "PointingRay"]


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


@dataclass(frozen=True, eq=False)
class EpisodeRecord:
    """What an episode event says: the episode, who points, the ray and where it lands.

    While the episode lasts the ray is the running smoothed one; when it ends, the stabilised
    one (:func:`deixis.referencing.core.episode_ray`).

    Attributes:
        episode: the episode's id (-1 when it has none: an update with no start).
        person: track id of the person; arm: ``left`` / ``right`` / ``unknown``.
        ray_model: the ray model that made the ray.
        t_start: seconds, the episode's first frame; t_end: its last (None while it lasts).
        origin, direction: (3,) world frame; direction unit, after the user's direction offset when a
            calibration profile has one (the direction the hit was found with). sigma_rad: angular
            uncertainty.
        hit, plane, target, probabilities: the scene resolution (None / empty without a scene).
        frames: pointing frames in the episode so far.
    """

    episode: int
    person: int
    arm: str
    ray_model: str
    t_start: float
    origin: np.ndarray
    direction: np.ndarray
    sigma_rad: float
    hit: np.ndarray | None = None
    plane: str | None = None
    target: str | None = None
    probabilities: dict[str, float] = field(default_factory=dict)
    frames: int = 0
    t_end: float | None = None


@dataclass(frozen=True, eq=False)
class Heartbeat:
    """The status a heartbeat carries.

    A processed frame reports ``people``, ``hands``, ``pointing`` (arms) and ``episodes_open``;
    a dropped frame (``dropped``) reports whether the source is ``stalled`` and its ``error``.
    Both report the run's ``frames_seen`` and ``frames_dropped`` so far.
    """

    frames_seen: int
    frames_dropped: int
    people: int = 0
    hands: int = 0
    pointing: int = 0
    episodes_open: int = 0
    dropped: bool = False
    stalled: bool = False
    error: str | None = None


@dataclass(frozen=True, eq=False)
class Event:
    """A pointing event, or a heartbeat.

    ``kind``: ``episode_started``, ``episode_updated``, ``episode_ended`` (``data`` an
    :class:`EpisodeRecord`) or ``heartbeat`` (``data`` a :class:`Heartbeat`).
    """

    kind: str
    t: float
    frame_index: int
    data: EpisodeRecord | Heartbeat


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

    @property
    def ended_episodes(self) -> tuple[EpisodeRecord, ...]:
        """The records of the episodes that ended with this frame."""
        return tuple(e.data for e in self.events if e.kind == "episode_ended" and isinstance(e.data, EpisodeRecord))
