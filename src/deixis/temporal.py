"""Over time: person tracks, pointing episodes, the thesis' quartile stabilisation, and a
One Euro filter for a smoothed running estimate.

All stateful parts share one protocol: ``update(t, observation) -> state``, called on every
frame, empty ones included (``observation=None``).

- :class:`PersonTracker`: ids that persist across frames (greedy nearest neighbour on a body
  point within ``gate_m``; a track not seen for ``max_missed`` frames ends).
- :class:`EpisodeTracker`: a run of pointing frames of one person's arm, tolerating up to
  ``max_gap`` non-pointing frames; emits ``started`` / ``updated`` / ``ended`` events.
- :func:`stabilise`: the thesis' rule: drop the first and fourth quartiles of an episode's
  frames and estimate from the middle half (mean origin, normalised mean direction).
- :class:`OneEuroFilter` (Casiez, Roussel and Vogel, CHI 2012) on directions, for live use;
  :meth:`OneEuroFilter.lag_frames` measures the latency it costs on a step.

Example:
    >>> ep = EpisodeTracker(min_frames=2)
    >>> [e.kind for t in range(4) for e in ep.update(t * 0.1, np.array([1.0, 0, 0]), np.zeros(3))]
    ['started', 'updated', 'updated']
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TypedDict

import numpy as np
from scipy.optimize import linear_sum_assignment

__all__ = ["Episode", "EpisodeEvent", "EpisodeTracker", "FrameNote", "OneEuroFilter", "PersonId", "PersonTracker",
           "stabilise"]

#: a person's id: a track id, or the id a skeleton file gives (a whole number or a string)
PersonId = int | str


class FrameNote(TypedDict, total=False):
    """What one frame of an episode notes besides its ray: the ray's ``sigma`` (rad) and ``model``,
    and (from skeleton files) the ``user`` and the true ``target``."""

    sigma: float | None
    model: str
    user: str | None
    target: str | None


def stabilise(origins: np.ndarray, directions: np.ndarray) -> tuple[np.ndarray, np.ndarray, slice]:
    """The middle half of an episode (first and fourth quartiles dropped), averaged.

    Args:
        origins: (N, 3); directions: (N, 3) unit, in time order.

    Returns:
        (origin (3,), unit direction (3,), the slice of frames used). With fewer than 4 frames
        all of them are used.
    """
    o = np.asarray(origins, float).reshape(-1, 3)
    d = np.asarray(directions, float).reshape(-1, 3)
    n = len(d)
    if n == 0:
        raise ValueError("stabilise needs at least one frame")
    sl = slice(n // 4, n - n // 4) if n >= 4 else slice(0, n)
    mean_d = d[sl].mean(axis=0)
    norm = float(np.linalg.norm(mean_d))
    return o[sl].mean(axis=0), (mean_d / norm if norm > 1e-9 else d[sl][0]), sl


class OneEuroFilter:
    """One Euro low-pass filter on vectors (directions are re-normalised).

    Args:
        min_cutoff_hz: cutoff at rest (lower: smoother, more lag).
        beta: how much the cutoff rises with speed (higher: less lag when moving).
        d_cutoff_hz: cutoff of the derivative estimate.
    """

    def __init__(self, min_cutoff_hz: float = 1.0, beta: float = 0.5, d_cutoff_hz: float = 1.0,
                 normalise: bool = True) -> None:
        self.min_cutoff, self.beta, self.d_cutoff = min_cutoff_hz, beta, d_cutoff_hz
        self.normalise = normalise
        self.reset()

    def reset(self) -> None:
        self._t: float | None = None
        self._x: np.ndarray | None = None
        self._dx: np.ndarray | None = None

    @staticmethod
    def _alpha(cutoff: float, dt: float) -> float:
        tau = 1.0 / (2 * math.pi * cutoff)
        return 1.0 / (1.0 + tau / dt)

    def update(self, t: float, x: np.ndarray | None) -> np.ndarray | None:
        """Filter the value at time ``t`` (s); ``None`` keeps the state and returns it."""
        if x is None:
            return self._x
        x = np.asarray(x, float)
        if self._x is None or self._t is None or t <= self._t:
            self._t, self._x, self._dx = t, x.copy(), np.zeros_like(x)
            return self._x
        dt = t - self._t
        dx = (x - self._x) / dt
        a_d = self._alpha(self.d_cutoff, dt)
        prev_dx = self._dx if self._dx is not None else np.zeros_like(x)
        self._dx = a_d * dx + (1 - a_d) * prev_dx
        cutoff = self.min_cutoff + self.beta * float(np.linalg.norm(self._dx))
        a = self._alpha(cutoff, dt)
        y = a * x + (1 - a) * self._x
        if self.normalise:
            y = y / max(float(np.linalg.norm(y)), 1e-12)
        self._t, self._x = t, y
        return y

    def lag_frames(self, fps: float = 30.0, step_deg: float = 20.0, settle: float = 0.9) -> int:
        """Frames until the output covers ``settle`` of a ``step_deg`` step in direction."""
        f = OneEuroFilter(self.min_cutoff, self.beta, self.d_cutoff)
        a = np.array([1.0, 0.0, 0.0])
        b = np.array([math.cos(math.radians(step_deg)), math.sin(math.radians(step_deg)), 0.0])
        for k in range(10):
            f.update(k / fps, a)
        for k in range(1, 300):
            y = f.update((9 + k) / fps, b)
            ang = math.degrees(math.acos(max(-1.0, min(1.0, float(y @ a)))))
            if ang >= settle * step_deg:
                return k
        return 300


@dataclass
class Episode:
    """One pointing episode: its frames' times, origins and directions."""

    person: PersonId
    arm: str
    t: list[float] = field(default_factory=list)
    origins: list[np.ndarray] = field(default_factory=list)
    directions: list[np.ndarray] = field(default_factory=list)
    extra: list[FrameNote] = field(default_factory=list)

    @property
    def t_start(self) -> float:
        return self.t[0]

    @property
    def t_end(self) -> float:
        return self.t[-1]

    def stabilised(self) -> tuple[np.ndarray, np.ndarray]:
        o, d, _ = stabilise(np.array(self.origins), np.array(self.directions))
        return o, d


@dataclass(frozen=True, eq=False)
class EpisodeEvent:
    """``kind`` is ``started``, ``updated`` or ``ended``; ``smoothed`` is the running direction."""

    kind: str
    episode: Episode
    t: float
    smoothed: np.ndarray | None = None


class EpisodeTracker:
    """Pointing episodes of one (person, arm).

    Args:
        max_gap: non-pointing frames tolerated inside an episode.
        min_frames: frames before an episode counts (``started`` is emitted then).
        smoother: a :class:`OneEuroFilter` for the running estimate (None: no smoothing).
    """

    def __init__(self, person: PersonId = 0, arm: str = "right", *, max_gap: int = 3, min_frames: int = 3,
                 smoother: OneEuroFilter | None = None) -> None:
        self.person, self.arm = person, arm
        self.max_gap, self.min_frames = max_gap, min_frames
        self.smoother = smoother
        self._ep: Episode | None = None
        self._gap = 0
        self._started = False

    @property
    def active(self) -> Episode | None:
        return self._ep if self._started else None

    @property
    def idle(self) -> bool:
        """No episode, started or pending: the tracker holds no state worth keeping."""
        return self._ep is None

    def update(self, t: float, direction: np.ndarray | None, origin: np.ndarray | None = None,
               extra: FrameNote | None = None) -> list[EpisodeEvent]:
        """Feed one frame (``direction`` None when this arm is not pointing)."""
        events: list[EpisodeEvent] = []
        if direction is not None:
            if self._ep is None:
                self._ep = Episode(self.person, self.arm)
                self._started = False
                if self.smoother:
                    self.smoother.reset()
            self._gap = 0
            self._ep.t.append(float(t))
            self._ep.origins.append(np.asarray(origin if origin is not None else np.zeros(3), float))
            self._ep.directions.append(np.asarray(direction, float))
            self._ep.extra.append(FrameNote(**extra) if extra else FrameNote())
            sm = self.smoother.update(t, direction) if self.smoother else None
            if not self._started and len(self._ep.t) >= self.min_frames:
                self._started = True
                events.append(EpisodeEvent("started", self._ep, t, sm))
            elif self._started:
                events.append(EpisodeEvent("updated", self._ep, t, sm))
            return events
        if self._ep is not None:
            self._gap += 1
            if self._gap > self.max_gap:
                if self._started:
                    events.append(EpisodeEvent("ended", self._ep, t))
                self._ep, self._started, self._gap = None, False, 0
        return events

    def flush(self, t: float) -> list[EpisodeEvent]:
        """End an open episode (at the end of a finite source)."""
        if self._ep is not None and self._started:
            ev = [EpisodeEvent("ended", self._ep, t)]
        else:
            ev = []
        self._ep, self._started, self._gap = None, False, 0
        return ev


class PersonTracker:
    """Stable ids for people across frames: the optimal one-to-one assignment of this frame's
    people to the live tracks by 3D distance (``scipy.optimize.linear_sum_assignment``), pairs
    farther than ``gate_m`` apart left unmatched; a track unseen for ``max_missed`` frames ends."""

    def __init__(self, gate_m: float = 0.6, max_missed: int = 15) -> None:
        self.gate_m, self.max_missed = gate_m, max_missed
        self._tracks: dict[int, tuple[np.ndarray, int]] = {}
        self._next = 0

    def update(self, t: float, positions: list[np.ndarray] | None) -> list[int]:
        """Ids for this frame's people, in the order given (``None``/``[]``: nobody)."""
        pos = [np.asarray(p, float) for p in (positions or [])]
        ids: list[int] = [-1] * len(pos)
        keys = list(self._tracks)
        free = set(keys)
        if pos and keys:
            cost = np.linalg.norm(np.array(pos)[:, None, :] - np.array([self._tracks[k][0] for k in keys])[None], axis=2)
            gated = np.where(cost <= self.gate_m, cost, 1e6)  # beyond the gate: never preferred
            for i, j in zip(*linear_sum_assignment(gated), strict=True):
                if cost[i, j] <= self.gate_m:
                    ids[i] = keys[j]
                    free.discard(keys[j])
        for i, p in enumerate(pos):
            if ids[i] < 0:
                ids[i] = self._next
                self._next += 1
            self._tracks[ids[i]] = (p, 0)
        for k in list(free):
            p, missed = self._tracks[k]
            if missed + 1 > self.max_missed:
                del self._tracks[k]
            else:
                self._tracks[k] = (p, missed + 1)
        return ids
