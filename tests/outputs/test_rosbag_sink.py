"""Ros2BagSink: write hand-built results, read the bag back with rosbags' AnyReader."""

from __future__ import annotations

import json
import logging
from collections import defaultdict

import numpy as np
import pytest

pytest.importorskip("rosbags")

from rosbags.highlevel import AnyReader  # noqa: E402

from deixis.errors import InputError, OutputExistsError  # noqa: E402
from deixis.outputs.rosbag import Ros2BagSink  # noqa: E402
from deixis.pipeline.types import EpisodeRecord, Event, FrameResult, Heartbeat, PointingRay  # noqa: E402

T0 = 1_700_000_000.25


def ray(origin, direction, hit=None, target=None, person=1):
    d = np.asarray(direction, float)
    return PointingRay(person=person, arm="right", model="fused", origin=np.asarray(origin, float),
                       direction=d / np.linalg.norm(d), sigma_rad=0.05,
                       hit=None if hit is None else np.asarray(hit, float),
                       plane="wall" if hit is not None else None, target=target,
                       probabilities={target: 0.9} if target else {})


def episode(**kw):
    return EpisodeRecord(1, 1, "right", "fused", T0, np.array([0.0, 0.0, 1.5]), np.array([1.0, 0.0, 0.0]), 0.05, **kw)


def results():
    r0 = FrameResult(0, T0, None, rays=(
        ray([0.0, 0.0, 1.5], [1, 0, 0], hit=[2.0, 0.0, 1.5], target="door"),
        ray([0.1, 0.2, 1.4], [0, 1, 0]),
    ), events=(Event("episode_started", T0, 0, episode(hit=np.array([2.0, 0.0, 1.5]), target="door")),))
    r1 = FrameResult(1, T0 + 0.1, None)
    r2 = FrameResult(2, T0 + 0.2, None, rays=(
        ray([0.0, 0.0, 1.5], [0, 0, -1], hit=[0.0, 0.0, 0.0]),  # a hit but no target
    ), events=(Event("episode_ended", T0 + 0.2, 2, episode(frames=np.int64(3), t_end=T0 + 0.2)),
               Event("heartbeat", T0 + 0.2, 2, Heartbeat(3, 0, people=1))))
    return [r0, r1, r2]


def read_bag(path):
    out = defaultdict(list)
    with AnyReader([path]) as reader:
        for conn, t, raw in reader.messages():
            out[conn.topic].append((t, reader.deserialize(raw, conn.msgtype), conn.msgtype))
    return out


def ns(t):
    return round(t * 1e9)


@pytest.mark.parametrize("storage", ["mcap", "sqlite3"])
def test_round_trip(tmp_path, storage):
    path = tmp_path / "out"
    with Ros2BagSink(path, storage=storage) as sink:
        for r in results():
            sink.write(r)
    assert (path / "metadata.yaml").exists()
    assert list(path.glob("*.mcap" if storage == "mcap" else "*.db3"))
    assert sink.counts == {"/deixis/hit": 2, "/deixis/markers": 3, "/deixis/events": 3}
    bag = read_bag(path)
    assert {k: len(v) for k, v in bag.items()} == sink.counts

    hits = bag["/deixis/hit"]
    assert [t for t, _, _ in hits] == [ns(T0), ns(T0 + 0.2)]
    assert hits[0][2] == "geometry_msgs/msg/PointStamped"
    p0, p1 = hits[0][1], hits[1][1]
    assert (p0.point.x, p0.point.y, p0.point.z) == (2.0, 0.0, 1.5)
    assert (p1.point.x, p1.point.y, p1.point.z) == (0.0, 0.0, 0.0)
    assert p0.header.frame_id == "world"
    assert p0.header.stamp.sec * 10**9 + p0.header.stamp.nanosec == ns(T0)

    markers = bag["/deixis/markers"]
    assert [t for t, _, _ in markers] == [ns(T0), ns(T0 + 0.1), ns(T0 + 0.2)]
    kinds = [[(m.ns, m.type, m.action) for m in arr.markers] for _, arr, _ in markers]
    clear = ("", 0, 3)  # DELETEALL first in every array
    assert kinds == [
        [clear, ("deixis/rays", 0, 0), ("deixis/targets", 2, 0), ("deixis/rays", 0, 0)],
        [clear],
        [clear, ("deixis/rays", 0, 0)],  # the hit has no target: no sphere
    ]
    arrow = markers[0][1].markers[3]
    pts = np.array([[p.x, p.y, p.z] for p in arrow.points])
    np.testing.assert_allclose(pts, [[0.1, 0.2, 1.4], [0.1, 2.2, 1.4]])
    sphere = markers[0][1].markers[2]
    assert (sphere.pose.position.x, sphere.pose.position.z) == (2.0, 1.5)
    assert sphere.header.frame_id == "world"

    events = bag["/deixis/events"]
    assert [t for t, _, _ in events] == [ns(T0), ns(T0 + 0.2), ns(T0 + 0.2)]
    got = [json.loads(m.data) for _, m, _ in events]
    assert got[0] == {"event": "episode_started", "t": T0, "frame": 0, "episode": 1, "person": 1, "arm": "right",
                      "ray_model": "fused", "t_start": T0, "origin": [0.0, 0.0, 1.5], "direction": [1.0, 0.0, 0.0],
                      "sigma_deg": 2.865, "hit": [2.0, 0.0, 1.5], "plane": None, "target": "door",
                      "probabilities": {}, "frames": 0}
    assert got[1]["event"] == "episode_ended" and got[1]["frames"] == 3 and got[1]["t_end"] == T0 + 0.2
    assert got[2] == {"event": "heartbeat", "t": T0 + 0.2, "frame": 2, "people": 1, "hands": 0, "pointing": 0,
                      "episodes_open": 0, "frames_seen": 3, "frames_dropped": 0}


def test_existing_path_and_overwrite(tmp_path):
    path = tmp_path / "out"
    Ros2BagSink(path).close()
    with pytest.raises(OutputExistsError, match="exists; pass overwrite=True"):
        Ros2BagSink(path)
    with Ros2BagSink(path, overwrite=True, storage="sqlite3") as sink:
        sink.write(results()[0])
    assert {k: len(v) for k, v in read_bag(path).items()} == {
        "/deixis/hit": 1, "/deixis/markers": 1, "/deixis/events": 1}
    other = tmp_path / "precious"
    other.mkdir()
    (other / "notes.txt").write_text("keep me")
    with pytest.raises(OutputExistsError, match="not a ROS 2 bag"):
        Ros2BagSink(other, overwrite=True)
    assert (other / "notes.txt").exists()
    file = tmp_path / "file.bag"
    file.write_text("old")
    with pytest.raises(OutputExistsError):
        Ros2BagSink(file)
    Ros2BagSink(file, overwrite=True).close()
    assert file.is_dir()


def test_close_is_idempotent_and_empty_bag_is_readable(tmp_path, caplog):
    sink = Ros2BagSink(tmp_path / "empty")
    sink.close()
    sink.close()
    assert read_bag(tmp_path / "empty") == {}
    with caplog.at_level(logging.WARNING):
        sink.write(results()[0])  # after close: logged, not raised
    assert "closed" in caplog.text


def test_bad_results_are_logged_not_raised(tmp_path, caplog):
    good = results()[0]
    nan_ray = PointingRay(person=0, arm="left", model="fused", origin=np.array([np.nan, 0, 0]),
                          direction=np.array([1.0, 0, 0]), sigma_rad=0.1)
    with caplog.at_level(logging.WARNING), Ros2BagSink(tmp_path / "bad") as sink:
        sink.write(FrameResult(0, float("nan"), None, rays=good.rays))
        sink.write(FrameResult(1, -1.0, None))
        sink.write(FrameResult(2, T0, None, rays=(nan_ray,) + good.rays))
    assert sink.skipped == 2
    assert "timestamp must be finite" in caplog.text and "left out" in caplog.text
    bag = read_bag(tmp_path / "bad")
    assert len(bag["/deixis/markers"]) == 1 and len(bag["/deixis/hit"]) == 1
    assert [m.ns for m in bag["/deixis/markers"][0][1].markers].count("deixis/rays") == 2


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"storage": "rosbag1"}, r"storage must be one of \['mcap', 'sqlite3'\], got 'rosbag1'"),
    ({"arrow_length_m": 0.0}, "arrow_length_m must be a finite number > 0"),
])
def test_bad_arguments(tmp_path, kwargs, match):
    with pytest.raises(InputError, match=match):
        Ros2BagSink(tmp_path / "x", **kwargs)
    assert not (tmp_path / "x").exists()


@pytest.mark.slow
def test_a_sigkilled_results_bag_keeps_its_flushed_chunks(tmp_path):
    import os
    import signal
    import subprocess
    import sys
    import time

    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    from deixis.sources.mcap_recover import recovered_copy

    bag = tmp_path / "bag"
    proc = subprocess.Popen([sys.executable, "-m", "deixis", "run", "synth", "--frames", "2000", "--ros-out",
                             str(bag), "--quiet"], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    deadline = time.time() + 120
    mcap = bag / "bag.mcap"
    while time.time() < deadline and (not mcap.exists() or mcap.stat().st_size < 20_000):
        time.sleep(0.1)
    os.kill(proc.pid, signal.SIGKILL)
    proc.communicate(timeout=30)
    assert not (bag / "metadata.yaml").exists()  # written at close only
    copy, _ = recovered_copy(mcap, tmp_path)
    with AnyReader([copy], default_typestore=get_typestore(Stores.ROS2_HUMBLE)) as r:
        topics = {c.topic for c in r.connections}
        n = sum(1 for _ in r.messages())
    assert "/deixis/markers" in topics and n > 10


def test_events_never_hold_nan(tmp_path):
    rec = EpisodeRecord(2, 0, "left", "fused", T0, np.zeros(3), np.array([np.nan, 0.0, 1.0]), float("nan"))
    with Ros2BagSink(tmp_path / "nan", storage="sqlite3") as sink:
        sink.write(FrameResult(0, T0, None, events=(Event("episode_updated", T0, 0, rec),)))
    (_, msg, _), = read_bag(tmp_path / "nan")["/deixis/events"]
    got = json.loads(msg.data)  # strict JSON: no NaN token
    assert got["direction"] == [None, 0.0, 1.0] and got["sigma_deg"] is None and got["episode"] == 2
