"""The episode stage: events carry the direction the hit was found with (after a user's
direction offset), the same rule as the skeleton-file chain."""

import numpy as np

from deixis.direction.skeleton import Ray
from deixis.pipeline.config import PipelineConfig
from deixis.pipeline.episodes import EpisodeStage
from deixis.referencing.core import Resolved

_TILT = np.array([0.0, 0.6, 0.8])  # the "calibrated" direction the resolver answers with


def _resolve(ray: Ray, person: int) -> Resolved:
    return Resolved(ray.origin + 2.0 * _TILT, "wall", "A", {"A": 1.0}, _TILT, True)


def test_events_carry_the_resolved_direction_and_ids_in_order():
    stage = EpisodeStage(PipelineConfig(min_frames=2, max_gap=1), _resolve)
    raw = Ray(np.array([0.0, 0.0, 1.0]), np.array([1.0, 0.0, 0.0]), "shoulder_wrist", "right", 0.05)
    events = []
    for i in range(5):
        events += stage.update(0.1 * i, i, {(3, "right"): raw})
    events += stage.finish(0.5, 5)
    kinds = [e.kind for e in events]
    assert kinds[0] == "episode_started" and kinds[-1] == "episode_ended"
    for e in events:
        assert np.allclose(e.data.direction, _TILT) and e.data.target == "A" and e.data.episode == 0
        assert e.data.person == 3 and e.data.arm == "right" and e.data.ray_model == "shoulder_wrist"


def test_without_a_scene_the_raw_ray_is_reported():
    stage = EpisodeStage(PipelineConfig(min_frames=2, max_gap=1), lambda ray, person: None)
    raw = Ray(np.array([0.0, 0.0, 1.0]), np.array([0.0, 0.0, 1.0]), "fused", "left", 0.05)
    events = [e for i in range(4) for e in stage.update(0.1 * i, i, {(0, "left"): raw})]
    assert events and all(np.allclose(e.data.direction, [0.0, 0.0, 1.0]) and e.data.target is None
                          for e in events)
