"""The episode stage: one tracker per (person, arm), episode ids, and the episode events.

Each frame's primary ray of a pointing arm feeds that arm's :class:`deixis.temporal.EpisodeTracker`
(a few missed frames tolerated, ``min_frames`` before an episode starts, One Euro smoothing of
the running direction). Each event's data is an :class:`~deixis.pipeline.types.EpisodeRecord`:
the episode's id, person, arm, ray and where it lands (:func:`deixis.referencing.core.resolve`):
the running smoothed ray while it lasts, the thesis' stabilised ray
(:func:`deixis.referencing.core.episode_ray`, with the one sigma rule) when it ends. Idle trackers are dropped, and an episode longer than ``max_episode_frames`` is closed, so
memory stays flat over long runs.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from deixis.direction.skeleton import Ray
from deixis.pipeline.config import PipelineConfig
from deixis.pipeline.types import EpisodeRecord, Event
from deixis.referencing.core import Resolved, episode_ray
from deixis.temporal import Episode, EpisodeTracker, FrameNote, OneEuroFilter

__all__ = ["EpisodeStage"]

Key = tuple[int, str]


class EpisodeStage:
    """Episodes of every (person, arm) (see the module docstring).

    Args:
        config: the pipeline configuration (``max_gap``, ``min_frames``, ``smoothing``,
            ``max_episode_frames``, ``primary``).
        resolve: ray, person -> :class:`Resolved` (or None without a scene).
        next_id: the id of the next episode (a resumed run continues the numbering).
    """

    def __init__(self, config: PipelineConfig, resolve: Callable[[Ray, int], Resolved | None], *,
                 next_id: int = 0) -> None:
        self.config = config
        self._resolve = resolve
        self.trackers: dict[Key, EpisodeTracker] = {}
        self._ids: dict[Key, int] = {}
        self.next_id = next_id

    @property
    def open_count(self) -> int:
        return sum(1 for tr in self.trackers.values() if tr.active is not None)

    def _tracker(self, key: Key) -> EpisodeTracker:
        tr = self.trackers.get(key)
        if tr is None:
            cfg = self.config
            sm = OneEuroFilter(**cfg.smoothing) if cfg.smoothing else None  # type: ignore[arg-type]
            tr = EpisodeTracker(key[0], key[1], max_gap=cfg.max_gap, min_frames=cfg.min_frames, smoother=sm)
            self.trackers[key] = tr
        return tr

    def _event(self, kind: str, key: Key, ep: Episode, t: float, index: int, ray: Ray) -> Event:
        if kind == "episode_started":
            self._ids[key] = self.next_id
            self.next_id += 1
        res = self._resolve(ray, key[0])
        # the direction the hit was found with: after a user's direction offset, as in the
        # skeleton-file chain (deixis.referencing.skeletons)
        d = res.direction if res is not None and res.direction is not None else ray.direction
        data = EpisodeRecord(
            self._ids.get(key, -1), key[0], key[1], ray.model, ep.t_start, ray.origin, d, ray.sigma_rad,
            res.hit if res else None, res.plane if res else None, res.target if res else None,
            dict(res.probabilities) if res else {}, len(ep.t), ep.t_end if kind == "episode_ended" else None)
        if kind == "episode_ended":
            self._ids.pop(key, None)
        return Event(kind, t, index, data)

    def _ended(self, key: Key, ep: Episode, t: float, index: int) -> Event:
        models = [x["model"] for x in ep.extra if "model" in x]
        model = max(set(models), key=models.count) if models else self.config.primary
        return self._event("episode_ended", key, ep, t, index, episode_ray(ep, model))

    def update(self, t: float, index: int, primary: dict[Key, Ray]) -> list[Event]:
        """One frame: the primary ray of every pointing arm (arms not in it are not pointing)."""
        events: list[Event] = []
        for key in sorted(set(primary) | set(self.trackers), key=str):
            r = primary.get(key)
            tr = self._tracker(key)
            if r is not None and tr.active is not None and len(tr.active.t) >= self.config.max_episode_frames:
                r = None  # cap: an endless "episode" is closed and a new one starts
            extra = FrameNote(sigma=r.sigma_rad, model=r.model) if r is not None else None
            for ev in tr.update(t, None if r is None else r.direction, None if r is None else r.origin, extra):
                ep = ev.episode
                if ev.kind == "ended":
                    events.append(self._ended(key, ep, t, index))
                else:
                    d = ev.smoothed if ev.smoothed is not None else ep.directions[-1]
                    run = Ray(ep.origins[-1], d / np.linalg.norm(d), r.model if r is not None else self.config.primary,
                              key[1], r.sigma_rad if r is not None else 0.1)
                    events.append(self._event(f"episode_{ev.kind}", key, ep, t, index, run))
        for key in [k for k, tr in self.trackers.items() if k not in primary and tr.idle]:
            del self.trackers[key]  # flat memory over long runs
        return events

    def finish(self, t: float, index: int) -> list[Event]:
        """End every open episode (the end of a finite source)."""
        events = [self._ended(key, ev.episode, t, index)
                  for key, tr in list(self.trackers.items()) for ev in tr.flush(t)]
        self.trackers.clear()
        return events
