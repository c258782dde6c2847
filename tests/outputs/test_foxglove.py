"""FoxgloveSink: MCAP recording, the live WebSocket server, overwrite and loopback rules."""

from __future__ import annotations

import inspect
import json
import math
import os
import signal
import socket
import struct
import subprocess
import sys
import threading
import time
from pathlib import Path

import cv2
import numpy as np
import pytest

pytest.importorskip("foxglove", reason="foxglove-sdk (extra 'foxglove') is not installed")

from deixis.errors import InputError, MissingDependencyError, OutputExistsError  # noqa: E402
from deixis.outputs.foxglove import TOPICS, FoxgloveSink  # noqa: E402
from deixis.outputs.foxglove_messages import heat, ns, quat_from_matrix  # noqa: E402
from deixis.outputs.records import event_to_json  # noqa: E402
from deixis.pipeline.types import EpisodeRecord, Event, FrameResult, Heartbeat, PointingRay  # noqa: E402
from deixis.targets import scene_from_dict  # noqa: E402

SCENE = {"planes": [{"name": "wall", "point": [6, 0, 0], "normal": [-1, 0, 0]}],
         "targets": [{"id": "W1", "plane": "wall", "center": [6, 0, 1.5], "size": [0.7, 0.7]}]}
SUBPROTOCOLS = ["foxglove.sdk.v1", "foxglove.websocket.v1"]
T0 = 1_700_000_000.25  # seconds, an epoch time with a fraction


@pytest.fixture(scope="module")
def sample():
    from deixis.synth import render_pointing_scene

    return render_pointing_scene(seed=1)


@pytest.fixture
def scene():
    return scene_from_dict(SCENE)


def make_ray(sample, p_w1: float = 0.8) -> PointingRay:
    h = sample.truth.hands[0]
    c2w = sample.frame.camera.cam2world
    origin = c2w[:3, :3] @ h.fingertip + c2w[:3, 3]
    return PointingRay(person=0, arm=h.arm, model="fused", origin=origin,
                       direction=h.direction_world, sigma_rad=0.05, hit=np.array([6.0, 0.0, 1.5]),
                       plane="wall", target="W1", probabilities={"W1": p_w1, "none": 1 - p_w1},
                       hand_box=h.hand_box.xyxy, origin_cam=h.fingertip, direction_cam=h.direction)


def make_results(sample) -> list[FrameResult]:
    ray = make_ray(sample)
    started = Event("episode_started", T0, 0, EpisodeRecord(1, 0, ray.arm, ray.model, T0, ray.origin, ray.direction,
                                                            ray.sigma_rad, ray.hit, ray.plane, ray.target,
                                                            ray.probabilities, frames=1))
    beat = Event("heartbeat", T0 + 2 / 30, 2, Heartbeat(2, 1, dropped=True, error="frame unreadable"))
    return [
        FrameResult(0, T0, sample.frame, rays=(ray,), events=(started,)),
        FrameResult(1, T0 + 1 / 30, sample.frame),  # nothing pointing: empty rays
        FrameResult(2, T0 + 2 / 30, None, events=(beat,), error="frame unreadable"),  # dropped
    ]


# --------------------------------------------------------------------------------------------
# a minimal MCAP summary reader (no dependency): channels, schemas and the statistics record


def _string(buf: bytes, i: int) -> tuple[str, int]:
    (n,) = struct.unpack_from("<I", buf, i)
    return buf[i + 4 : i + 4 + n].decode(), i + 4 + n


def read_mcap_summary(path: Path) -> dict:
    data = path.read_bytes()
    magic = b"\x89MCAP0\r\n"
    assert data[:8] == magic and data[-8:] == magic, "not a complete MCAP file"
    footer = len(data) - 8 - 29
    assert data[footer] == 0x02, "no footer record before the trailing magic"
    (summary_start,) = struct.unpack_from("<Q", data, footer + 9)
    schemas, channels, stats = {}, {}, None
    i = summary_start
    while i < footer:
        op = data[i]
        (length,) = struct.unpack_from("<Q", data, i + 1)
        body = data[i + 9 : i + 9 + length]
        if op == 0x03:  # Schema: id u16, name, encoding, data
            (sid,) = struct.unpack_from("<H", body, 0)
            schemas[sid], _ = _string(body, 2)
        elif op == 0x04:  # Channel: id u16, schema_id u16, topic, message_encoding, metadata
            cid, sid = struct.unpack_from("<HH", body, 0)
            topic, j = _string(body, 4)
            encoding, _ = _string(body, j)
            channels[cid] = {"topic": topic, "encoding": encoding, "schema_id": sid}
        elif op == 0x0B:  # Statistics
            msg_count, = struct.unpack_from("<Q", body, 0)
            start, end = struct.unpack_from("<QQ", body, 8 + 2 + 4 * 4)
            (n,) = struct.unpack_from("<I", body, 8 + 2 + 16 + 16)
            counts = {}
            for k in range(n // 10):
                cid, cnt = struct.unpack_from("<HQ", body, 8 + 2 + 16 + 16 + 4 + 10 * k)
                counts[cid] = cnt
            stats = {"messages": msg_count, "start": start, "end": end, "by_id": counts}
        i += 9 + length
    for ch in channels.values():
        ch["schema"] = schemas.get(ch.pop("schema_id"))
    assert stats is not None, "no statistics record in the summary"
    by_topic = {ch["topic"]: stats["by_id"].get(cid, 0) for cid, ch in channels.items()}
    return {"channels": channels, "counts": by_topic, **stats}


# --------------------------------------------------------------------------------------------
# (a) MCAP recording


def test_mcap_has_the_topics_and_counts(tmp_path, sample, scene):
    path = tmp_path / "out.mcap"
    results = make_results(sample)
    with FoxgloveSink(mcap_path=path, scene=scene) as sink:
        assert sink.port is None
        for r in results:
            sink.write(r)
    summary = read_mcap_summary(path)
    per_frame = {TOPICS[k]: 2 for k in ("image", "scene", "points", "tf", "camera_info")}
    assert summary["counts"] == {**per_frame, TOPICS["events"]: 2}
    assert summary["messages"] == 12
    schemas = {ch["topic"]: (ch["encoding"], ch["schema"]) for ch in summary["channels"].values()}
    assert schemas[TOPICS["events"]] == ("json", "deixis.Event")
    assert schemas[TOPICS["image"]] == ("protobuf", "foxglove.CompressedImage")
    assert schemas[TOPICS["scene"]] == ("protobuf", "foxglove.SceneUpdate")
    assert schemas[TOPICS["points"]] == ("protobuf", "foxglove.PointCloud")
    assert schemas[TOPICS["tf"]] == ("protobuf", "foxglove.FrameTransform")
    # log times are the results' timestamps in nanoseconds
    assert summary["start"] == round(T0 * 1e9)
    assert summary["end"] == round((T0 + 2 / 30) * 1e9)


def test_mcap_message_contents(tmp_path, sample, scene):
    mcap_reader = pytest.importorskip("mcap.reader", reason="the mcap reader library is not installed")
    path = tmp_path / "out.mcap"
    results = make_results(sample)
    with FoxgloveSink(mcap_path=path, scene=scene, point_stride=8) as sink:
        for r in results:
            sink.write(r)
    with path.open("rb") as f:
        msgs = [(ch.topic, m.log_time, m.data) for _, ch, m in mcap_reader.make_reader(f).iter_messages()]
    events = [(t, json.loads(d)) for topic, t, d in msgs if topic == TOPICS["events"]]
    assert events == [(round(T0 * 1e9), event_to_json(results[0].events[0])),
                      (round((T0 + 2 / 30) * 1e9), event_to_json(results[2].events[0]))]
    image = next(d for topic, _, d in msgs if topic == TOPICS["image"])
    jpeg = image[image.index(b"\xff\xd8"):]  # the JPEG inside the protobuf message
    assert cv2.imdecode(np.frombuffer(jpeg, np.uint8), cv2.IMREAD_COLOR).shape == (480, 640, 3)
    points = [d for topic, _, d in msgs if topic == TOPICS["points"]]
    depth = sample.frame.depth[::8, ::8]
    assert len(points[0]) >= 16 * int(np.count_nonzero(depth))  # 16 bytes a point
    # the panel is coloured by the ray's probability, grey in the frame without rays
    scenes = [d for topic, _, d in msgs if topic == TOPICS["scene"]]
    assert b"W1 0.80" in scenes[0] and b"W1 0.00" in scenes[1]
    red = lambda p: b"\x09" + struct.pack("<d", heat(p)[0])  # noqa: E731 - Color.r, field 1
    assert red(0.8) in scenes[0] and red(0.8) not in scenes[1] and red(0.0) in scenes[1]


def test_existing_mcap_is_not_overwritten(tmp_path):
    path = tmp_path / "out.mcap"
    path.write_bytes(b"keep me")
    with pytest.raises(OutputExistsError, match=r"out\.mcap exists; pass overwrite=True"):
        FoxgloveSink(mcap_path=path)
    assert path.read_bytes() == b"keep me"
    FoxgloveSink(mcap_path=path, overwrite=True).close()
    assert path.read_bytes()[:8] == b"\x89MCAP0\r\n"


def test_defaults_listen_on_loopback():
    params = inspect.signature(FoxgloveSink).parameters
    assert params["host"].default == "127.0.0.1"
    assert params["serve"].default is False
    assert params["overwrite"].default is False


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({}, "serve=True or an mcap_path"),
        ({"serve": True, "point_stride": 0}, "point_stride must be an integer >= 1"),
        ({"serve": True, "point_stride": 1.5}, "point_stride must be an integer >= 1"),
        ({"serve": True, "port": 70000}, r"port must be an integer in 0\.\.65535"),
        ({"serve": True, "host": ""}, "host must be a non-empty"),
        ({"serve": True, "flush_interval_s": -1}, "flush_interval_s must be seconds >= 0"),
    ],
)
def test_bad_arguments(kwargs, match):
    with pytest.raises(InputError, match=match):
        FoxgloveSink(**kwargs)


def test_missing_sdk_names_the_extra(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "foxglove", None)
    with pytest.raises(MissingDependencyError, match=r"pip install 'deixis\[foxglove\]'"):
        FoxgloveSink(mcap_path=tmp_path / "x.mcap")


def test_bad_results_are_logged_not_raised_and_close_is_idempotent(tmp_path, sample, caplog):
    path = tmp_path / "out.mcap"
    ray = make_ray(sample)
    bad_box = PointingRay(0, "left", "fused", np.zeros(3), np.array([1.0, 0, 0]), 0.1,
                          hand_box=(1, 2, 3))  # type: ignore[arg-type]
    sink = FoxgloveSink(mcap_path=path)
    sink.write("not a result")  # type: ignore[arg-type]
    sink.write(FrameResult(0, T0, sample.frame, rays=(ray, bad_box),
                           events=(Event("episode_started", T0, 0, EpisodeRecord(
                               0, 0, "left", "fused", np.float32(1.5), np.zeros(3, np.float32),
                               np.array([math.nan, 0.0, 1.0]), math.nan)),)))
    sink.close()
    sink.close()
    sink.write(FrameResult(1, T0 + 1, sample.frame))  # after close: ignored
    assert "expected a FrameResult, got str" in caplog.text
    assert "could not publish image of frame 0" in caplog.text
    counts = read_mcap_summary(path)["counts"]
    assert counts[TOPICS["events"]] == 1 and counts[TOPICS["scene"]] == 1
    assert TOPICS["image"] not in counts  # the SDK records a channel with its first message


@pytest.mark.parametrize("seed", range(6))
def test_quaternion_round_trip(seed):
    rng = np.random.default_rng(seed)
    if seed < 3:  # half turns exercise the branches where the trace is negative
        axis = np.eye(3)[seed]
        r = 2 * np.outer(axis, axis) - np.eye(3)
    else:
        q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        r = q * np.sign(np.linalg.det(q))
    x, y, z, w = quat_from_matrix(r)
    back = np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])
    np.testing.assert_allclose(back, r, atol=1e-12)


@pytest.mark.parametrize(("t", "t_ns"), [(0.0, 0), (1.5, 1_500_000_000), (T0, round(T0 * 1e9)),
                                       (-1.0, 0), (math.nan, None), ("x", None)])
def test_seconds_to_nanoseconds(t, t_ns):
    assert ns(t) == t_ns


# --------------------------------------------------------------------------------------------
# (b) the live server


def _listening_addresses(port: int) -> set[str] | None:
    """Local addresses listening on ``port`` per /proc/net/tcp{,6} (None off Linux)."""
    found: set[str] = set()
    tables = [Path("/proc/net/tcp"), Path("/proc/net/tcp6")]
    if not tables[0].exists():
        return None
    for table in tables:
        if not table.exists():
            continue
        for line in table.read_text().splitlines()[1:]:
            local, state = line.split()[1], line.split()[3]
            addr, p = local.split(":")
            if state == "0A" and int(p, 16) == port:
                found.add(addr)
    return found


def test_live_server_delivers_events(sample):
    from websockets.sync.client import connect

    sink = FoxgloveSink(serve=True, port=0)
    try:
        port = sink.port
        assert port and port > 0
        addrs = _listening_addresses(port)
        if addrs is not None:
            assert addrs == {"0100007F"}, f"server must listen on 127.0.0.1 only, got {addrs}"
        with connect(f"ws://127.0.0.1:{port}", subprotocols=SUBPROTOCOLS, open_timeout=5,
                     close_timeout=2, max_size=None) as ws:
            assert ws.subprotocol in SUBPROTOCOLS  # 0.30 picks foxglove.sdk.v1
            info, channels = None, {}
            deadline = time.monotonic() + 5
            while (info is None or TOPICS["events"] not in channels) and time.monotonic() < deadline:
                msg = json.loads(ws.recv(timeout=max(deadline - time.monotonic(), 0.01)))
                if msg["op"] == "serverInfo":
                    info = msg
                elif msg["op"] == "advertise":
                    channels.update({c["topic"]: c for c in msg["channels"]})
            assert info is not None and info["name"] == "deixis"
            assert set(TOPICS.values()) <= set(channels)
            events_ch = channels[TOPICS["events"]]
            assert (events_ch["encoding"], events_ch["schemaName"]) == ("json", "deixis.Event")
            image_ch = channels[TOPICS["image"]]
            ws.send(json.dumps({"op": "subscribe",
                                "subscriptions": [{"id": 7, "channelId": events_ch["id"]},
                                                  {"id": 8, "channelId": image_ch["id"]}]}))
            ray = make_ray(sample)
            event = Event("episode_started", T0, 3, EpisodeRecord(4, 0, ray.arm, ray.model, T0, ray.origin,
                                                                  ray.direction, ray.sigma_rad, target="W1"))
            result = FrameResult(3, T0, sample.frame, rays=(make_ray(sample),), events=(event,))
            got: dict[int, bytes] = {}
            deadline = time.monotonic() + 5
            while len(got) < 2 and time.monotonic() < deadline:
                sink.write(result)  # again until the server has taken the subscriptions
                try:
                    while len(got) < 2:
                        msg = ws.recv(timeout=0.2)
                        if isinstance(msg, bytes):
                            got.setdefault(struct.unpack_from("<I", msg, 1)[0], msg)
                except TimeoutError:
                    continue
            assert set(got) == {7, 8}, f"message data arrived for subscriptions {set(got)} only"
            data = got[7]
            assert data[0] == 0x01  # message data: op, subscription id, log time, payload
            assert struct.unpack_from("<Q", data, 5)[0] == round(T0 * 1e9)
            assert json.loads(data[13:]) == event_to_json(event)
            image = got[8][13:]
            jpeg = np.frombuffer(image[image.index(b"\xff\xd8"):], np.uint8)
            assert cv2.imdecode(jpeg, cv2.IMREAD_COLOR).shape == (480, 640, 3)
    finally:
        sink.close()
    assert _refused_within(port, 3.0), f"port {port} still accepts connections after close()"


def _refused_within(port: int, seconds: float) -> bool:
    """True when connecting to ``port`` on loopback is refused within ``seconds``."""
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        try:
            socket.create_connection(("127.0.0.1", port), timeout=0.5).close()
        except ConnectionRefusedError:
            return True
        except OSError:
            pass
        time.sleep(0.05)
    return False


# --------------------------------------------------------------------------------------------
# durability: what survives a SIGKILL

_WRITER = """
import sys, time
import numpy as np
from deixis.camera import Camera, Intrinsics
from deixis.frame import RGBDFrame
from deixis.pipeline.types import Event, FrameResult, Heartbeat
from deixis.outputs.foxglove import FoxgloveSink
frame = RGBDFrame(np.full((120, 160, 3), 90, np.uint8), np.full((120, 160), 2.0, np.float32),
                  Camera(Intrinsics(130.0, 130.0, 79.5, 59.5, 160, 120)))
sink = FoxgloveSink(mcap_path=sys.argv[1], flush_interval_s=0)
for i in range(5):
    sink.write(FrameResult(i, 1.0 + i, frame, events=(Event("heartbeat", 1.0 + i, i, Heartbeat(i + 1, 0)),)))
print("written", flush=True)
time.sleep(60)
"""


def test_sigkill_keeps_every_flushed_result(tmp_path):
    stream_reader = pytest.importorskip("mcap.stream_reader",
                                        reason="the mcap reader library is not installed")
    from mcap.records import Channel, Message

    path = tmp_path / "killed.mcap"
    script = tmp_path / "writer.py"
    script.write_text(_WRITER)
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[2] / "src")}
    proc = subprocess.Popen([sys.executable, str(script), str(path)], stdout=subprocess.PIPE,
                            text=True, env=env)
    watchdog = threading.Timer(60, proc.kill)  # bounds the readline below
    watchdog.start()
    try:
        assert proc.stdout is not None
        line = proc.stdout.readline()  # until the writes are done (or the child dies)
        assert line.strip() == "written"
    finally:
        watchdog.cancel()
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=10)
        proc.stdout.close()
    topics, counts = {}, {}
    with path.open("rb") as f, pytest.raises(Exception):  # noqa: B017 - the file has no end
        for rec in stream_reader.StreamReader(f).records:
            if isinstance(rec, Channel):
                topics[rec.id] = rec.topic
            elif isinstance(rec, Message):
                counts[topics[rec.channel_id]] = counts.get(topics[rec.channel_id], 0) + 1
    assert counts[TOPICS["events"]] == 5 and counts[TOPICS["points"]] == 5
