"""RosbagSource on real ROS 1 / ROS 2 bags written with rosbags' own writers."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest

pytest.importorskip("rosbags")

from rosbags.rosbag1 import Writer as Writer1  # noqa: E402
from rosbags.rosbag2 import StoragePlugin  # noqa: E402
from rosbags.rosbag2 import Writer as Writer2
from rosbags.typesys import Stores, get_typestore  # noqa: E402

from deixis.camera import Camera, Intrinsics  # noqa: E402
from deixis.errors import InputError  # noqa: E402
from deixis.sources.ros_messages import header_stamp_ns, match_nearest  # noqa: E402
from deixis.sources.rosbag import RosbagSource  # noqa: E402
from deixis.synth import render_pointing_scene  # noqa: E402

COLOR = "/camera/color/image_raw"
DEPTH = "/camera/aligned_depth_to_color/image_raw"
INFO = "/camera/aligned_depth_to_color/camera_info"
IMAGE, COMPRESSED, CAMERA_INFO = ("sensor_msgs/msg/Image", "sensor_msgs/msg/CompressedImage",
                                  "sensor_msgs/msg/CameraInfo")
T0 = 1_700_000_000_123_456_789  # ns
DT = 33_333_333


@pytest.fixture(scope="module")
def scene():
    return render_pointing_scene(seed=1).frame


def _store(ros: int):
    return get_typestore(Stores.ROS1_NOETIC if ros == 1 else Stores.ROS2_HUMBLE)


def _header(ts, stamp_ns: int):
    t = ts.types
    kw = {"stamp": t["builtin_interfaces/msg/Time"](sec=stamp_ns // 10**9, nanosec=stamp_ns % 10**9),
          "frame_id": "camera"}
    if "seq" in (f[0] for f in ts.fielddefs["std_msgs/msg/Header"][1]):
        kw["seq"] = 0
    return t["std_msgs/msg/Header"](**kw)


def image(ts, stamp_ns: int, arr: np.ndarray, encoding: str, bigendian: bool = False):
    a = np.ascontiguousarray(arr)
    if bigendian:
        a = a.astype(a.dtype.newbyteorder(">"))
    h = a.shape[0]
    data = a.view(np.uint8).reshape(-1)
    return ts.types[IMAGE](header=_header(ts, stamp_ns), height=h, width=a.shape[1],
                           encoding=encoding, is_bigendian=int(bigendian), step=data.size // h,
                           data=data)


def color_msg(ts, stamp_ns: int, rgb: np.ndarray, encoding: str):
    if encoding in ("png", "jpeg"):
        ok, buf = cv2.imencode("." + encoding.replace("jpeg", "jpg"), rgb[..., ::-1])
        assert ok
        return COMPRESSED, ts.types[COMPRESSED](header=_header(ts, stamp_ns), format=encoding,
                                                data=buf.reshape(-1))
    alpha = np.full(rgb.shape[:2] + (1,), 255, np.uint8)
    arr = {"rgb8": rgb, "bgr8": rgb[..., ::-1], "rgba8": np.concatenate([rgb, alpha], 2),
           "bgra8": np.concatenate([rgb[..., ::-1], alpha], 2), "mono8": rgb[..., 0]}[encoding]
    return IMAGE, image(ts, stamp_ns, arr, encoding)


def depth_msg(ts, stamp_ns: int, depth_m: np.ndarray, encoding: str, scale: float = 0.001):
    arr = np.round(depth_m / scale).astype(np.uint16) if encoding == "16UC1" else depth_m.astype(np.float32)
    return IMAGE, image(ts, stamp_ns, arr, encoding)


def info_msg(ts, stamp_ns: int, intr: Intrinsics):
    k = [intr.fx, 0.0, intr.cx, 0.0, intr.fy, intr.cy, 0.0, 0.0, 1.0]
    p = [intr.fx, 0.0, intr.cx, 0.0, 0.0, intr.fy, intr.cy, 0.0, 0.0, 0.0, 1.0, 0.0]
    names = {f[0] for f in ts.fielddefs[CAMERA_INFO][1]}
    up = "K" in names  # ROS 1 spells K, D, R, P
    t = ts.types
    kw = {"header": _header(ts, stamp_ns), "height": intr.height, "width": intr.width,
          "distortion_model": "plumb_bob", ("D" if up else "d"): np.zeros(5),
          ("K" if up else "k"): np.array(k), ("R" if up else "r"): np.eye(3).reshape(-1),
          ("P" if up else "p"): np.array(p), "binning_x": 0, "binning_y": 0,
          "roi": t["sensor_msgs/msg/RegionOfInterest"](x_offset=0, y_offset=0, height=0, width=0,
                                                       do_rectify=False)}
    return CAMERA_INFO, t[CAMERA_INFO](**kw)


def write_bag(path: Path, messages, ros: int = 2, storage: str = "sqlite3") -> Path:
    """``messages``: (topic, log_ns, (msgtype, msg or raw bytes)) in any order."""
    ts = _store(ros)
    writer = (Writer1(path) if ros == 1 else Writer2(
        path, version=9,
        storage_plugin=StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3))
    conns = {}
    with writer as w:
        for topic, log_ns, (msgtype, msg) in messages:
            if topic not in conns:
                conns[topic] = w.add_connection(topic, msgtype, typestore=ts)
            if isinstance(msg, bytes):
                raw = msg
            elif ros == 1:
                raw = ts.serialize_ros1(msg, msgtype)
            else:
                raw = ts.serialize_cdr(msg, msgtype)
            w.write(conns[topic], log_ns, raw)
    return path


def frames(scene, n: int = 3):
    """n distinct (rgb, depth) pairs derived from the rendered scene."""
    return [(np.roll(scene.color, 7 * i, axis=1), scene.depth + np.float32(0.01 * i) * (scene.depth > 0))
            for i in range(n)]


def rgbd_messages(scene, ros: int = 2, n: int = 3, color_enc: str = "rgb8",
                  depth_enc: str = "16UC1", prefix: str = "/camera", info: bool = True,
                  stamps=None):
    ts = _store(ros)
    stamps = [T0 + i * DT for i in range(n)] if stamps is None else stamps
    out = []
    if info:
        out.append((f"{prefix}/aligned_depth_to_color/camera_info", T0,
                    info_msg(ts, T0, scene.camera.intrinsics)))
    for i, (rgb, d) in enumerate(frames(scene, n)):
        log_ns = T0 + i * DT + 1000
        out.append((f"{prefix}/color/image_raw", log_ns, color_msg(ts, stamps[i], rgb, color_enc)))
        out.append((f"{prefix}/aligned_depth_to_color/image_raw", log_ns,
                    depth_msg(ts, stamps[i], d, depth_enc)))
    return out


# -------------------------------------------------------------------------------- round trips


@pytest.mark.parametrize(
    ("ros", "storage", "color_enc", "depth_enc"),
    [
        (1, "", "rgb8", "16UC1"),
        (1, "", "bgra8", "32FC1"),
        (2, "sqlite3", "bgr8", "32FC1"),
        (2, "mcap", "rgba8", "16UC1"),
    ],
)
def test_raw_round_trip(tmp_path, scene, ros, storage, color_enc, depth_enc):
    name = "run.bag" if ros == 1 else "run"
    bag = write_bag(tmp_path / name, rgbd_messages(scene, ros, 3, color_enc, depth_enc), ros, storage)
    with RosbagSource(bag) as src:
        assert (src.color_topic, src.depth_topic, src.info_topic) == (COLOR, DEPTH, INFO)
        assert src.length == 3 and src.live is False and src.name == "rosbag"
        items = list(src)
    assert [it.index for it in items] == [0, 1, 2]
    for i, (item, (rgb, d)) in enumerate(zip(items, frames(scene, 3), strict=True)):
        assert item.error == "" and item.frame is not None
        assert item.meta["stamp_ns"] == T0 + i * DT
        assert item.timestamp == pytest.approx((T0 + i * DT) / 1e9, abs=1e-6)
        assert item.frame.timestamp == item.timestamp
        np.testing.assert_array_equal(item.frame.color, rgb)
        assert item.frame.depth.dtype == np.float32
        tol = 0.0005 + 1e-6 if depth_enc == "16UC1" else 1e-6
        assert np.max(np.abs(item.frame.depth - d)) <= tol
        assert item.frame.camera.intrinsics == scene.camera.intrinsics


def test_storage_file_directly_and_metadata_path(tmp_path, scene):
    for storage, suffix in (("sqlite3", ".db3"), ("mcap", ".mcap")):
        bag = write_bag(tmp_path / storage, rgbd_messages(scene, 2, 2), 2, storage)
        (file,) = bag.glob("*" + suffix)
        for path in (file, bag / "metadata.yaml"):
            src = RosbagSource(path)
            assert src.length == 2
            assert all(it.frame is not None for it in src)


def test_compressed_png_colour_is_exact_and_jpeg_close(tmp_path, scene):
    bag = write_bag(tmp_path / "png", rgbd_messages(scene, 2, 2, "png"))
    items = list(RosbagSource(bag))
    for item, (rgb, _) in zip(items, frames(scene, 2), strict=True):
        np.testing.assert_array_equal(item.frame.color, rgb)
    bag = write_bag(tmp_path / "jpg.bag", rgbd_messages(scene, 1, 1, "jpeg"), ros=1)
    (item,) = list(RosbagSource(bag))
    assert np.mean(np.abs(item.frame.color.astype(int) - scene.color.astype(int))) < 4


def test_mono8_colour_and_big_endian_depth(tmp_path, scene):
    ts = _store(2)
    d_mm = np.round(scene.depth * 1000).astype(np.uint16)
    msgs = [(INFO, T0, info_msg(ts, T0, scene.camera.intrinsics)),
            (COLOR, T0, color_msg(ts, T0, scene.color, "mono8")),
            (DEPTH, T0, (IMAGE, image(ts, T0, d_mm, "16UC1", bigendian=True)))]
    (item,) = list(RosbagSource(write_bag(tmp_path / "mono", msgs)))
    assert item.frame.color.shape == scene.color.shape
    np.testing.assert_array_equal(item.frame.color, np.repeat(scene.color[..., :1], 3, axis=2))
    np.testing.assert_allclose(item.frame.depth, d_mm * np.float32(0.001), atol=1e-6)


def test_depth_scale_and_invalid_float_depth(tmp_path, scene):
    ts = _store(2)
    intr = Intrinsics(100, 100, 1.5, 0.5, 4, 2)
    raw = np.array([[0, 10000, 20000, 65535], [1, 2, 3, 4]], np.uint16)
    bad = np.array([[np.nan, np.inf, -1.0, 1.25], [0.0, 2.5, -np.inf, 3.0]], np.float32)
    rgb = np.zeros((2, 4, 3), np.uint8)
    for enc, depth, scale, expect in (("16UC1", raw, 0.0001, raw * np.float32(0.0001)),
                                      ("32FC1", bad, 0.001, [[0, 0, 0, 1.25], [0, 2.5, 0, 3.0]])):
        msgs = [(INFO, T0, info_msg(ts, T0, intr)), (COLOR, T0, color_msg(ts, T0, rgb, "rgb8")),
                (DEPTH, T0, (IMAGE, image(ts, T0, depth, enc)))]
        (item,) = list(RosbagSource(write_bag(tmp_path / enc, msgs), depth_scale=scale))
        np.testing.assert_allclose(item.frame.depth, np.asarray(expect, np.float32), atol=1e-7)


# -------------------------------------------------------------------------------- topics


def test_automatic_and_explicit_topics_with_two_cameras(tmp_path, scene):
    msgs = rgbd_messages(scene, 2, 2, prefix="/cam1") + rgbd_messages(scene, 2, 2, "bgr8", prefix="/cam2")
    bag = write_bag(tmp_path / "two", msgs)
    with pytest.raises(InputError, match=r"which topic is the depth image; candidates "
                                         r"\['/cam1/aligned_depth_to_color/image_raw', "
                                         r"'/cam2/aligned_depth_to_color/image_raw'\]"):
        RosbagSource(bag)
    # the colour topic chosen, depth and camera info follow its namespace
    src = RosbagSource(bag, color_topic="/cam2/color/image_raw")
    assert src.depth_topic == "/cam2/aligned_depth_to_color/image_raw"
    assert src.info_topic == "/cam2/aligned_depth_to_color/camera_info"
    src = RosbagSource(bag, color_topic="/cam1/color/image_raw",
                       depth_topic="/cam2/aligned_depth_to_color/image_raw",
                       info_topic="/cam1/aligned_depth_to_color/camera_info")
    assert (src.color_topic, src.depth_topic) == ("/cam1/color/image_raw",
                                                  "/cam2/aligned_depth_to_color/image_raw")
    assert src.length == 2


def test_prefers_raw_colour_over_compressed_and_depth_info_over_colour_info(tmp_path, scene):
    ts = _store(2)
    msgs = rgbd_messages(scene, 2, 1)
    msgs += [(COLOR + "/compressed", T0, color_msg(ts, T0, scene.color, "png")),
             ("/camera/color/camera_info", T0, info_msg(ts, T0, scene.camera.intrinsics.scaled(320, 240))),
             ("/camera/depth/image_rect_raw", T0, depth_msg(ts, T0, scene.depth, "16UC1"))]
    src = RosbagSource(write_bag(tmp_path / "many", msgs))
    assert (src.color_topic, src.depth_topic, src.info_topic) == (COLOR, DEPTH, INFO)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"depth_topic": "/nope"}, r"has no topic '/nope' \(depth image\); topics found: "
                                   r".*/camera/color/image_raw \(sensor_msgs/msg/Image, 1 msgs\)"),
        ({"depth_topic": INFO}, "depth image topic .*camera_info is sensor_msgs/msg/CameraInfo, "
                                "expected sensor_msgs/msg/Image"),
        ({"color_topic": DEPTH, "depth_topic": DEPTH}, "are both"),
        ({"info_topic": COLOR}, "camera info topic"),
    ],
)
def test_bad_explicit_topics(tmp_path, scene, kwargs, match):
    bag = write_bag(tmp_path / "b", rgbd_messages(scene, 2, 1))
    with pytest.raises(InputError, match=match):
        RosbagSource(bag, **kwargs)


def test_bag_without_depth_names_the_topics_found(tmp_path, scene):
    msgs = [m for m in rgbd_messages(scene, 2, 2) if m[0] != DEPTH]
    bag = write_bag(tmp_path / "nodepth", msgs)
    with pytest.raises(InputError, match="has no depth image topic") as err:
        RosbagSource(bag)
    assert COLOR in str(err.value) and INFO in str(err.value)


def test_bag_without_camera_info(tmp_path, scene):
    msgs = rgbd_messages(scene, 1, 2, info=False)
    bag = write_bag(tmp_path / "noinfo.bag", msgs, ros=1)
    with pytest.raises(InputError, match=r"has no sensor_msgs/msg/CameraInfo topic; pass camera="):
        RosbagSource(bag)
    src = RosbagSource(bag, camera=Camera(scene.camera.intrinsics))
    assert src.info_topic is None and [it.frame is not None for it in src] == [True, True]


# -------------------------------------------------------------------------------- bad files


def test_bad_paths(tmp_path):
    with pytest.raises(InputError, match="does not exist"):
        RosbagSource(tmp_path / "missing.bag")
    (tmp_path / "empty.bag").write_bytes(b"")
    with pytest.raises(InputError, match=r"is empty \(0 bytes\)"):
        RosbagSource(tmp_path / "empty.bag")
    for name in ("text.bag", "text.mcap", "text.db3"):
        (tmp_path / name).write_text("this is not a bag\n")
        with pytest.raises(InputError, match="could not be read as a ROS [12] bag"):
            RosbagSource(tmp_path / name)
    (tmp_path / "notes.txt").write_text("hello")
    with pytest.raises(InputError, match=r"expected a ROS 1 .bag file.*got a .txt file"):
        RosbagSource(tmp_path / "notes.txt")
    (tmp_path / "folder").mkdir()
    with pytest.raises(InputError, match="without metadata.yaml"):
        RosbagSource(tmp_path / "folder")


@pytest.mark.parametrize(("name", "ros", "storage"), [("t.bag", 1, ""), ("t", 2, "sqlite3"),
                                                      ("t", 2, "mcap")])
def test_truncated_bag(tmp_path, scene, name, ros, storage):
    bag = write_bag(tmp_path / name, rgbd_messages(scene, ros, 2), ros, storage)
    file = bag if ros == 1 else next(f for f in bag.iterdir() if f.suffix in (".db3", ".mcap"))
    file.write_bytes(file.read_bytes()[: file.stat().st_size // 2])
    with pytest.raises(InputError, match=f"could not be read as a ROS {ros} bag"):
        RosbagSource(bag)


# -------------------------------------------------------------------------------- time, errors


def test_out_of_order_stamps_are_sorted_and_matched_by_header_time(tmp_path, scene):
    ts = _store(2)
    fr = frames(scene, 3)
    # header stamps 2, 0, 1 (x DT) in bag order; colour 5 ms late; one colour with no depth
    order = [2, 0, 1]
    msgs = [(INFO, T0, info_msg(ts, T0, scene.camera.intrinsics))]
    for j, i in enumerate(order):
        stamp = T0 + i * DT
        msgs.append((DEPTH, T0 + j, depth_msg(ts, stamp, fr[i][1], "32FC1")))
        msgs.append((COLOR, T0 + j, color_msg(ts, stamp + 5_000_000, fr[i][0], "rgb8")))
    msgs.append((COLOR, T0 + 9, color_msg(ts, T0 + 10 * DT, fr[0][0], "rgb8")))
    src = RosbagSource(write_bag(tmp_path / "ooo", msgs))
    assert src.length == 3
    items = list(src)
    assert [it.meta["stamp_ns"] for it in items] == [T0, T0 + DT, T0 + 2 * DT]
    assert [it.meta["color_stamp_ns"] - it.meta["stamp_ns"] for it in items] == [5_000_000] * 3
    for it, (rgb, d) in zip(items, fr, strict=True):
        np.testing.assert_array_equal(it.frame.color, rgb)
        np.testing.assert_array_equal(it.frame.depth, d)
    # a tighter skew pairs nothing
    assert RosbagSource(tmp_path / "ooo", max_skew_s=0.001).length == 0


def test_corrupt_messages_give_error_items_and_the_run_goes_on(tmp_path, scene):
    msgs = rgbd_messages(scene, 2, 4)
    ts = _store(2)
    # frame 1: depth message cut short; frame 2: colour data shorter than height * step
    depth1 = next(i for i, m in enumerate(msgs) if m[0] == DEPTH and m[1] == T0 + DT + 1000)
    raw = bytes(ts.serialize_cdr(msgs[depth1][2][1], IMAGE))
    msgs[depth1] = (DEPTH, msgs[depth1][1], (IMAGE, raw[:100]))
    color2 = next(i for i, m in enumerate(msgs) if m[0] == COLOR and m[1] == T0 + 2 * DT + 1000)
    msg = msgs[color2][2][1]
    msg.data = msg.data[:-10]
    src = RosbagSource(write_bag(tmp_path / "corrupt", msgs))
    assert src.length == 4
    items = list(src)
    assert [it.frame is not None for it in items] == [True, False, False, True]
    assert [it.index for it in items] == [0, 1, 2, 3]
    assert DEPTH in items[1].error and "could not deserialize sensor_msgs/msg/Image" in items[1].error
    assert COLOR in items[2].error and "expected height * step" in items[2].error
    assert items[1].timestamp == pytest.approx((T0 + DT) / 1e9)


def test_unregistered_sizes_and_unsupported_encoding_are_error_items(tmp_path, scene):
    ts = _store(2)
    small = cv2.resize(scene.depth, (320, 240), interpolation=cv2.INTER_NEAREST)
    msgs = [(INFO, T0, info_msg(ts, T0, scene.camera.intrinsics)),
            (COLOR, T0, color_msg(ts, T0, scene.color, "rgb8")),
            (DEPTH, T0, depth_msg(ts, T0, small, "16UC1")),
            (COLOR, T0 + DT, (IMAGE, image(ts, T0 + DT, scene.color.astype(np.uint16), "rgb16"))),
            (DEPTH, T0 + DT, depth_msg(ts, T0 + DT, scene.depth, "16UC1"))]
    items = list(RosbagSource(write_bag(tmp_path / "unreg", msgs), depth_topic=DEPTH, color_topic=COLOR))
    assert items[0].frame is None and "must be registered" in items[0].error
    assert "(480, 640)" in items[0].error and "(240, 320)" in items[0].error
    assert items[1].frame is None and "'rgb16' is not supported" in items[1].error


def test_iterate_twice_and_close(tmp_path, scene):
    src = RosbagSource(write_bag(tmp_path / "twice", rgbd_messages(scene, 2, 3)))
    assert len(list(src)) == 3 and len(list(src)) == 3
    it = iter(src)
    next(it)
    src.close()
    src.close()
    assert list(it) == []


def test_helpers():
    assert match_nearest(np.array([0, 100, 200]), np.array([95, 160, 900]), 50).tolist() == [1, 2, -1]
    assert match_nearest(np.array([], np.int64), np.array([1]), 50).tolist() == [-1]
    assert match_nearest(np.array([300, 0]), np.array([10, 290]), 20).tolist() == [1, 0]
    ts = _store(2)
    raw = ts.serialize_cdr(image(ts, T0, np.zeros((1, 1), np.uint16), "16UC1"), IMAGE)
    assert header_stamp_ns(raw, ros2=True) == T0
    ts1 = _store(1)
    raw1 = ts1.serialize_ros1(image(ts1, T0, np.zeros((1, 1), np.uint16), "16UC1"), IMAGE)
    assert header_stamp_ns(raw1, ros2=False) == T0
    assert header_stamp_ns(b"\x00\x01", ros2=True) is None


def test_a_crashed_mcap_bag_without_metadata_is_read_from_its_complete_records(scene, tmp_path):
    """A writer killed before close leaves no metadata.yaml and no MCAP footer; deixis reads every
    complete record of a copy (the input is not modified) and drops the torn tail."""
    from deixis.batch.recordings import open_source

    bag = write_bag(tmp_path / "bag", rgbd_messages(scene, n=3), storage="mcap")
    (bag / "metadata.yaml").unlink()
    mcap = next(bag.glob("*.mcap"))
    data = mcap.read_bytes()
    cut = data[: data.rindex(b"\x0f")]  # no DataEnd, footer or summary: as after a SIGKILL
    mcap.write_bytes(cut[: len(cut) - 5])  # and a torn last record
    before = mcap.read_bytes()
    src = open_source(str(bag))
    got = [item for item in src if item.frame is not None]
    src.close()
    assert len(got) >= 1 and got[0].frame.shape == scene.depth.shape
    assert mcap.read_bytes() == before
