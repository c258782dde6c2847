"""outputs/records.py: the JSON of the typed records (full precision in, rounded JSON out)."""

import json
import math

import numpy as np
import pytest

from deixis.outputs.jsonl import event_line
from deixis.outputs.records import (
    episode_result_to_json,
    episode_to_json,
    event_to_json,
    frame_to_json,
    ray_to_json,
)
from deixis.pipeline import EpisodeRecord, Event, Heartbeat, Pipeline, PipelineConfig, PointingRay
from deixis.referencing.skeletons import EpisodeResult
from deixis.sources.base import SourceItem
from deixis.sources.synthetic import SyntheticSequenceSource, demo_scene


@pytest.fixture(scope="module")
def run():
    cfg = PipelineConfig(detector="truth", gesture="truth", ray_models=("fused", "hand_geometry", "shoulder_wrist"))
    items = list(SyntheticSequenceSource(demo_scene(), frames=60))
    items[7] = SourceItem(7, items[7].timestamp, None, "unreadable depth")
    with Pipeline(cfg, scene=demo_scene()) as p:
        return list(p.run(items))


def test_episode_events_hold_full_precision_and_their_json_is_rounded(run):
    events = [e for r in run for e in r.events if e.kind.startswith("episode_")]
    ended = [e for e in events if e.kind == "episode_ended"]
    assert ended and all(isinstance(e.data, EpisodeRecord) for e in events)
    rec = ended[0].data
    assert rec.t_end is not None and rec.t_end > rec.t_start and rec.frames >= 3
    assert rec.target == "W1" and rec.plane == "wall" and rec.hit is not None
    assert np.linalg.norm(rec.direction) == pytest.approx(1.0)
    d = event_to_json(ended[0])
    assert list(d)[:4] == ["event", "t", "frame", "episode"] and d["event"] == "episode_ended"
    assert d["direction"] == [round(float(x), 6) for x in rec.direction]
    assert d["origin"] == [round(float(x), 5) for x in rec.origin]
    assert d["sigma_deg"] == round(math.degrees(rec.sigma_rad), 3)
    assert d["t_end"] == round(rec.t_end, 6) and d["target"] == "W1"
    assert sum(d["probabilities"].values()) == pytest.approx(1.0, abs=1e-4)
    started = next(e for e in events if e.kind == "episode_started")
    assert "t_end" not in event_to_json(started) and started.data.t_end is None
    assert run[-1].ended_episodes == tuple(e.data for e in run[-1].events if e.kind == "episode_ended")


def test_heartbeats_of_processed_and_dropped_frames(run):
    beat = next(e for e in run[20].events if e.kind == "heartbeat")
    assert isinstance(beat.data, Heartbeat) and beat.data.people == 1 and beat.data.frames_dropped == 1
    assert event_to_json(beat) == {"event": "heartbeat", "t": round(beat.t, 6), "frame": 20, "people": 1, "hands": 1,
                                   "pointing": beat.data.pointing, "episodes_open": beat.data.episodes_open,
                                   "frames_seen": beat.data.frames_seen, "frames_dropped": 1}
    dropped = run[7].events[0]
    assert dropped.data.dropped and dropped.data.error == "unreadable depth"
    assert set(event_to_json(dropped)) == {"event", "t", "frame", "frames_seen", "frames_dropped", "stalled", "error"}


def test_frame_json_holds_the_rays_in_both_frames(run):
    res = next(r for r in run if r.rays)
    d = frame_to_json(res)
    assert d["frame"] == res.index and len(d["rays"]) == len(res.rays) and d["people"][0]["id"] == res.person_ids[0]
    ray = d["rays"][0]
    assert ray["ray_model"] in ("fused", "hand_geometry", "shoulder_wrist") and ray["direction_cam"] is not None
    assert np.linalg.norm(ray["direction_cam"]) == pytest.approx(1.0, abs=1e-5)
    assert any(a["pointing"] for a in d["arms"]) and all(set(a) >= {"elbow_angle_deg", "why"} for a in d["arms"])
    json.dumps(d, allow_nan=False)  # JSON-ready as it is


def test_non_finite_values_never_reach_json():
    ray = PointingRay(0, "right", "fused", np.array([0.0, 0.0, 1.0]), np.array([1.0, 0.0, 0.0]), 0.05,
                      origin_cam=np.array([np.nan, 0.0, 1.0]), direction_cam=np.array([0.0, 0.0, 1.0]))
    assert ray_to_json(ray)["sigma_deg"] == 2.865
    rec = EpisodeRecord(3, 0, "right", "fused", 1.0, np.zeros(3), np.array([np.nan, 0.0, 1.0]), math.nan)
    line = json.loads(event_line(event_to_json(Event("episode_updated", 1.0, 4, rec))))
    assert line["direction"] == [None, 0.0, 1.0] and line["sigma_deg"] is None


def test_skeleton_episode_json_names_user_and_truth_only_when_known():
    ep = EpisodeResult("anna-1", None, "left", "shoulder_wrist", 0.5, 1.25, np.array([0.1, 0.2, 1.4]),
                       np.array([0.6, 0.0, 0.8]), np.array([3.0, 0.1234567, 2.0]), "ceiling", "C1", {"C1": 0.123456})
    d = episode_result_to_json(ep)
    assert "user" not in d and "true_target" not in d and d["hit"] == [3.0, 0.12346, 2.0]
    assert d["probabilities"] == {"C1": 0.12346}
    ep2 = EpisodeResult(7, "anna", "left", "shoulder_wrist", 0.5, 1.25, np.zeros(3), np.array([0.0, 0.0, 1.0]),
                        None, None, None, {}, true_target="C2", deviation_m=0.4)
    d2 = episode_result_to_json(ep2)
    assert d2["user"] == "anna" and d2["true_target"] == "C2" and d2["deviation_m"] == 0.4 and d2["hit"] is None
    assert episode_to_json(EpisodeRecord(1, 0, "right", "m", 0.0, np.zeros(3), np.array([0.0, 0.0, 1.0]), 0.0,
                                         t_end=2.0000004))["t_end"] == 2.0
