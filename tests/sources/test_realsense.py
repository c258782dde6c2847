"""RealSenseSource: no-camera and bad-file errors, real recordings, conversion, retry/back-off.

The recordings are real RealSense files written by pyrealsense2's own recorder from a software
device (a depth and a colour sensor fed with known images); pyrealsense2 2.59 records ROS 2
``.db3`` only (its recorder rejects other names), so that is what they are.
"""

from __future__ import annotations

import logging
import math
import re
import sys
import threading
from types import SimpleNamespace

import numpy as np
import pytest

from deixis.camera import Camera, Intrinsics
from deixis.errors import InputError, MissingDependencyError, SourceError
from deixis.sources import realsense as rsmod
from deixis.sources.realsense import (
    RealSenseSource,
    _backoff_delay,
    frame_from_arrays,
    intrinsics_from_realsense,
)
from deixis.sources.realsense_frames import unpaired_reason

W, H = 64, 48
N_FRAMES = 3
DEPTH_FX, COLOR_FX = 50.0, 60.0
BASELINE_M = 0.01  # depth -> colour translation along x
SQUARE = (slice(16, 32), slice(24, 40))  # rows, cols of the nearer square in the depth image
FRAME_MS = 1000.0 / 30
EOF_MS = 500  # a recording ends when no frameset comes within this (keeps the tests fast)


@pytest.fixture(scope="module")
def rs():
    # ImportError too: the wheel needs the system's libusb-1.0 (Debian: libusb-1.0-0)
    return pytest.importorskip("pyrealsense2", exc_type=ImportError)


def depth_mm(i: int) -> np.ndarray:
    """A 1000 mm plane with a (700 + 10 i) mm square and two holes (0 = no reading)."""
    d = np.full((H, W), 1000, np.uint16)
    d[SQUARE] = 700 + 10 * i
    d[0, 0] = 0
    d[40:44, 2:6] = 0
    return d


def color_rgb(i: int) -> np.ndarray:
    """A gradient: red along columns, green along rows, blue = 40 * frame index."""
    c = np.zeros((H, W, 3), np.uint8)
    c[..., 0] = (np.arange(W) * 4)[None, :]
    c[..., 1] = (np.arange(H) * 5)[:, None]
    c[..., 2] = 40 * i
    return c


def record(rs, path, *, depth_units: float = 0.001, frames: int = N_FRAMES) -> None:
    """Record ``frames`` depth + colour framesets from a software device to ``path``."""

    def intr(fx):
        i = rs.intrinsics()
        i.width, i.height, i.ppx, i.ppy, i.fx, i.fy = W, H, W / 2 - 0.5, H / 2 - 0.5, fx, fx
        i.model, i.coeffs = rs.distortion.brown_conrady, [0.0] * 5
        return i

    def stream(kind, uid, fmt, bpp, fx):
        vs = rs.video_stream()
        vs.type, vs.index, vs.uid, vs.width, vs.height = kind, 0, uid, W, H
        vs.fps, vs.bpp, vs.fmt, vs.intrinsics = 30, bpp, fmt, intr(fx)
        return vs

    dev = rs.software_device()
    dev.register_info(rs.camera_info.serial_number, "SW0001")
    ds, cs = dev.add_sensor("Depth"), dev.add_sensor("Color")
    ds.add_read_only_option(rs.option.depth_units, depth_units)
    dp = ds.add_video_stream(stream(rs.stream.depth, 0, rs.format.z16, 2, DEPTH_FX)).as_video_stream_profile()
    cp = cs.add_video_stream(stream(rs.stream.color, 1, rs.format.rgb8, 3, COLOR_FX)).as_video_stream_profile()
    ext = rs.extrinsics()
    ext.rotation, ext.translation = [1.0, 0, 0, 0, 1.0, 0, 0, 0, 1.0], [BASELINE_M, 0.0, 0.0]
    dp.register_extrinsics_to(cp, ext)
    recorder = rs.recorder(str(path), dev)
    ds.open(dp)
    cs.open(cp)
    ds.start(rs.syncer())
    cs.start(rs.syncer())
    keep = []  # the pixel buffers must outlive on_video_frame
    for i in range(frames):
        for sensor, prof, arr, bpp in ((ds, dp, depth_mm(i), 2), (cs, cp, color_rgb(i), 3)):
            keep.append(arr)
            f = rs.software_video_frame()  # a fresh one per frame (reusing one corrupts memory)
            f.pixels, f.bpp, f.stride, f.profile = arr, bpp, W * bpp, prof
            f.timestamp, f.frame_number = 1000.0 + i * FRAME_MS, i
            f.domain = rs.timestamp_domain.hardware_clock
            sensor.on_video_frame(f)
    for s in (ds, cs):
        s.stop()
        s.close()
    recorder.pause()
    del recorder  # the file is complete once the recorder is gone


@pytest.fixture(scope="module")
def recording(rs, tmp_path_factory):
    path = tmp_path_factory.mktemp("realsense") / "rec.db3"
    record(rs, path)
    return path


# -------------------------------------------------------------------------------- arguments


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"serial": "123", "bag": "x.bag"}, "not both"),
    ({"width": 0}, "width must be a whole number >= 1, got 0"),
    ({"height": -1}, "height must be a whole number >= 1"),
    ({"fps": 1.5}, "fps must be a whole number, got 1.5"),
    ({"timeout_ms": 0}, "timeout_ms must be a whole number >= 1"),
    ({"max_retries": -1}, "max_retries must be a whole number >= 0, got -1"),
    ({"max_retries": True}, "max_retries must be a whole number >= 0"),
    ({"backoff_s": -0.1}, r"backoff_s must be a number >= 0"),
    ({"backoff_s": math.nan}, r"backoff_s must be a number >= 0"),
])
def test_bad_arguments(kwargs, match):
    with pytest.raises(InputError, match=match):
        RealSenseSource(**kwargs)


def test_missing_pyrealsense2_names_the_extra(monkeypatch):
    monkeypatch.setitem(sys.modules, "pyrealsense2", None)  # import fails
    with pytest.raises(MissingDependencyError, match=r"pip install 'deixis\[realsense\]'"):
        RealSenseSource()


# -------------------------------------------------------------------------------- live


def test_no_camera_says_how_to_read_a_recording(rs):
    if len(rs.context().query_devices()):
        pytest.skip("a RealSense camera is connected")
    with pytest.raises(SourceError, match=r"no RealSense camera found.*bag=PATH"):
        RealSenseSource()
    with pytest.raises(SourceError, match=r"query_devices\(\) is empty"):
        RealSenseSource(serial="123456789")


# -------------------------------------------------------------------------------- files


def test_missing_recording(rs, tmp_path):
    path = tmp_path / "nope.bag"
    with pytest.raises(InputError, match=r"RealSense recording .*nope\.bag does not exist"):
        RealSenseSource(bag=path)


def test_recording_that_is_a_folder(rs, tmp_path):
    with pytest.raises(InputError, match="is not a file"):
        RealSenseSource(bag=tmp_path)


@pytest.mark.parametrize("name", ["junk.bag", "junk.db3"])
def test_unreadable_recording(rs, tmp_path, name):
    path = tmp_path / name
    path.write_bytes(b"this is not a RealSense recording\n" * 8)
    with pytest.raises(InputError, match=rf"cannot read RealSense recording .*{name}"):
        RealSenseSource(bag=path)


def test_recording_not_aligned_round_trips(recording):
    with RealSenseSource(bag=recording, align_to_color=False, timeout_ms=EOF_MS) as src:
        assert src.live is False and src.length is None
        items = list(src)
    assert [it.index for it in items] == list(range(N_FRAMES))
    assert all(it.error == "" for it in items)
    for i, it in enumerate(items):
        f = it.frame
        assert f.depth.dtype == np.float32 and f.depth.shape == (H, W)
        assert np.allclose(f.depth, depth_mm(i) * 0.001, atol=1e-6)
        assert f.depth[0, 0] == 0 and np.all(f.depth[40:44, 2:6] == 0)
        assert np.array_equal(f.color, color_rgb(i))  # depth and colour of the same instant
        assert it.timestamp == pytest.approx((1000.0 + i * FRAME_MS) / 1000.0)
        assert it.meta["depth_frame_number"] == it.meta["color_frame_number"] == i
    cam = items[0].frame.camera
    assert cam.depth_scale == pytest.approx(0.001)
    assert cam.intrinsics == Intrinsics(DEPTH_FX, DEPTH_FX, W / 2 - 0.5, H / 2 - 0.5, W, H)
    assert cam.color_intrinsics == Intrinsics(COLOR_FX, COLOR_FX, W / 2 - 0.5, H / 2 - 0.5, W, H)
    expected = np.eye(4)
    expected[0, 3] = BASELINE_M
    assert np.allclose(cam.depth2color, expected, atol=1e-6)
    assert src._pipe is None  # the end of the file stopped the pipeline
    src.close()  # idempotent


def test_recording_aligned_to_colour(recording):
    with RealSenseSource(bag=recording, timeout_ms=EOF_MS) as src:
        items = list(src)
    assert len(items) == N_FRAMES
    for i, it in enumerate(items):
        f = it.frame
        cam = f.camera
        assert cam.intrinsics.fx == COLOR_FX and cam.color_intrinsics is None
        assert np.array_equal(f.color, color_rgb(i))
        near = np.float32((700 + 10 * i) * 0.001)
        values = np.unique(f.depth)
        assert np.all(np.isclose(values[:, None], [0.0, near, 1.0], atol=1e-6).any(axis=1)), values
        # the square seen by the narrower, shifted colour camera: centre and far corner
        assert f.depth[24, 32] == pytest.approx(near, abs=1e-6)
        assert f.depth[5, 5] == pytest.approx(1.0, abs=1e-6)
        assert np.mean(np.isclose(f.depth, 1.0)) > 0.5


def test_recording_plays_again_after_close(recording):
    src = RealSenseSource(bag=recording, align_to_color=False, timeout_ms=EOF_MS)
    first = [it.index for it in src]
    again = [it.index for it in src]
    assert first == again == list(range(N_FRAMES))
    src.close()


def test_depth_scale_comes_from_the_device(rs, tmp_path):
    path = tmp_path / "d405.db3"
    record(rs, path, depth_units=0.0001, frames=1)  # a D405-like 0.1 mm unit
    with RealSenseSource(bag=path, align_to_color=False, timeout_ms=EOF_MS) as src:
        (item,) = list(src)
    assert item.frame.camera.depth_scale == pytest.approx(0.0001)
    assert item.frame.depth[5, 5] == pytest.approx(0.1, abs=1e-6)


# -------------------------------------------------------------------------------- retries


class FlakyPipeline:
    """A camera stand-in: replays a real recording through a real pyrealsense2 pipeline and
    raises RuntimeError (as a timeout does) from ``wait_for_frames`` on the listed calls."""

    def __init__(self, rs, bag, fail_calls=()):
        self.rs, self.bag, self.fail_calls = rs, bag, set(fail_calls)
        self.inner = rs.pipeline()
        self.calls = 0

    def start(self, config):  # the live config asks for 640x480: play the recording instead
        rs = self.rs
        cfg = rs.config()
        cfg.enable_device_from_file(str(self.bag), repeat_playback=False)
        playback = cfg.resolve(rs.pipeline_wrapper(self.inner)).get_device().as_playback()
        playback.set_real_time(False)
        playback.pause()  # as RealSenseSource does: play once both sensors listen
        profile = self.inner.start(cfg)
        self.resumer = threading.Thread(target=playback.resume, daemon=True)
        self.resumer.start()  # resume() can wait for frames to be taken
        return profile

    def wait_for_frames(self, timeout_ms):
        self.calls += 1
        if self.calls in self.fail_calls:
            raise RuntimeError(f"Frame didn't arrive within {timeout_ms}")
        return self.inner.wait_for_frames(timeout_ms)

    def try_wait_for_frames(self, timeout_ms):
        return self.inner.try_wait_for_frames(timeout_ms)

    def stop(self):
        self.inner.stop()
        self.resumer.join(timeout=1.0)


class UnpluggedPipeline:
    def start(self, config):
        raise RuntimeError("No device connected")

    def stop(self):
        raise RuntimeError("not started")


def factory(*pipelines):
    """Hand out ``pipelines`` in turn, then unplugged ones."""
    queue = list(pipelines)
    return lambda: queue.pop(0) if queue else UnpluggedPipeline()


@pytest.fixture
def sleeps(monkeypatch):
    waits: list[float] = []
    monkeypatch.setattr(rsmod, "_sleep", waits.append)
    return waits


def test_transient_misses_are_items_then_retries_run_out(rs, recording, sleeps, caplog):
    pipe = FlakyPipeline(rs, recording, fail_calls={2, 4})
    src = RealSenseSource(align_to_color=False, timeout_ms=200, max_retries=3, backoff_s=0.25,
                          _pipeline_factory=factory(pipe))
    assert src.live is True and src.length is None
    with caplog.at_level(logging.WARNING, logger="deixis.sources.realsense"):
        items = list(src)
    good = [it for it in items if it.frame is not None]
    missed = [it for it in items if it.frame is None]
    assert [it.index for it in items] == list(range(len(items)))
    # every recorded frame arrives despite the two injected timeouts, in order
    assert [int(it.frame.color[0, 0, 2]) for it in good] == [40 * i for i in range(N_FRAMES)]
    # 2 injected misses, then the recording ends: 1 real timeout + 3 failed restarts
    assert len(missed) == 2 + 4
    assert all("no frameset within 200 ms" in it.error for it in missed)
    assert [it.meta["miss"] for it in missed] == [1, 1, 1, 2, 3, 4]
    assert "No device connected" in missed[-1].error
    assert missed[-1].timestamp == good[-1].timestamp  # the clock does not go back
    assert sleeps == [0.25, 0.25, 0.25, 0.5, 1.0]  # reset after a frame, doubling in a row
    gave_up = [r for r in caplog.records if r.levelno == logging.ERROR]
    assert len(gave_up) == 1 and "4 framesets missed in a row, giving up" in gave_up[0].getMessage()
    assert src._pipe is None
    src.close()


def test_reconnect_restarts_the_pipeline(rs, recording, sleeps):
    first = FlakyPipeline(rs, recording, fail_calls={2, 3})  # two misses in a row: "unplugged"
    second = FlakyPipeline(rs, recording)  # "plugged in again"
    src = RealSenseSource(timeout_ms=200, max_retries=2, backoff_s=0.0,
                          _pipeline_factory=factory(first, second))
    items = list(src)
    good = [it for it in items if it.frame is not None]
    # frame 0 from the first pipeline, then the restarted one delivers all of its frames
    assert [int(it.frame.color[0, 0, 2]) for it in good] == [0] + [40 * i for i in range(N_FRAMES)]
    assert second.calls > 0
    assert items[-1].frame is None and items[-1].meta["miss"] == 3


@pytest.mark.parametrize(("miss", "base", "expected"), [
    (1, 0.0, 0.0),
    (1, 0.5, 0.5),
    (2, 0.5, 1.0),
    (4, 0.5, 4.0),
    (5, 0.5, rsmod.BACKOFF_CAP_S),
    (50, 0.5, rsmod.BACKOFF_CAP_S),
    (3, 20.0, 20.0),  # a base beyond the cap is kept, not doubled
])
def test_backoff_delay(miss, base, expected):
    assert _backoff_delay(miss, base) == expected


@pytest.mark.parametrize(("keys", "last", "skew", "why"), [
    (((0, 1000.0), (0, 1000.0)), (None, None), 16.7, ""),  # the first pair
    (((1, 1033.3), (1, 1040.0)), ((0, 1000.0), (0, 1000.0)), 16.7, ""),
    (((2, 1066.7), (1, 1033.3)), ((1, 1033.3), (1, 1033.3)), 16.7, "delivered already"),
    (((2, 1066.7), (2, 1066.7)), ((2, 1066.7), (1, 1033.3)), 16.7, "delivered already"),
    (((2, 1066.7), (0, 1000.0)), (None, None), 16.7, r"66\.7 ms apart"),  # depth 0, 1 lost
    (((2, 1066.7), (0, 1000.0)), (None, None), None, ""),  # other clocks: not compared
])
def testunpaired_reason(keys, last, skew, why):
    got = unpaired_reason(keys, last, skew)
    assert (got == "") if why == "" else re.search(why, got)


# -------------------------------------------------------------------------------- conversion


CAM = Camera(Intrinsics(50.0, 50.0, 1.5, 1.0, 4, 3), depth_scale=0.001)
RGB = np.arange(36, dtype=np.uint8).reshape(3, 4, 3)


@pytest.mark.parametrize(("fmt", "color"), [
    ("rgb8", RGB),
    ("bgr8", RGB[..., ::-1]),
    ("rgba8", np.concatenate([RGB, np.full((3, 4, 1), 255, np.uint8)], axis=2)),
    ("bgra8", np.concatenate([RGB[..., ::-1], np.full((3, 4, 1), 7, np.uint8)], axis=2)),
])
def test_frame_from_arrays_colour_formats(fmt, color):
    depth = np.array([[0, 1, 1000, 65535]] * 3, np.uint16)
    f = frame_from_arrays(depth, color, CAM, 2.5, color_format=fmt, frame_id="7")
    assert np.array_equal(f.color, RGB) and f.color.flags.c_contiguous
    assert f.depth.dtype == np.float32
    assert f.depth[0].tolist() == pytest.approx([0.0, 0.001, 1.0, 65.535])
    assert f.timestamp == 2.5 and f.frame_id == "7"
    color_before = color.copy()
    f.color[:] = 0  # the frame owns its pixels (the camera's buffer is reused)
    assert np.array_equal(color, color_before)


@pytest.mark.parametrize(("depth", "color", "fmt", "match"), [
    (np.zeros((3, 4), np.float32), RGB, "rgb8", r"uint16 \(z16\), got \(3, 4\) float32"),
    (np.zeros((3, 4, 1), np.uint16), RGB, "rgb8", r"\(H, W\) uint16"),
    (np.zeros((3, 4), np.uint16), RGB, "yuyv", "colour format must be one of"),
    (np.zeros((3, 4), np.uint16), RGB, "rgba8", r"rgba8 must be \(H, W, 4\) uint8, got \(3, 4, 3\)"),
    (np.zeros((3, 4), np.uint16), RGB.astype(np.float32), "rgb8", "got \\(3, 4, 3\\) float32"),
    (np.zeros((2, 4), np.uint16), RGB, "rgb8", "depth must be"),
])
def test_frame_from_arrays_rejects(depth, color, fmt, match):
    with pytest.raises(InputError, match=match):
        frame_from_arrays(depth, color, CAM, color_format=fmt)


def _rs_intr(model, coeffs):
    return SimpleNamespace(fx=600.0, fy=601.0, ppx=319.5, ppy=239.5, width=640, height=480,
                           coeffs=coeffs, model=model)


def test_intrinsics_from_realsense(caplog):
    i = intrinsics_from_realsense(_rs_intr("distortion.brown_conrady", [0.1, -0.2, 0.001, 0.002, 0.05]))
    assert (i.fx, i.fy, i.cx, i.cy, i.width, i.height) == (600.0, 601.0, 319.5, 239.5, 640, 480)
    assert i.distortion == (0.1, -0.2, 0.001, 0.002, 0.05) and i.distortion_model == "plumb_bob"
    assert intrinsics_from_realsense(_rs_intr("distortion.inverse_brown_conrady", [0.0] * 5)).distortion == ()
    with caplog.at_level(logging.WARNING, logger="deixis.sources.realsense_frames"):
        j = intrinsics_from_realsense(_rs_intr("distortion.inverse_brown_conrady", [0.1, 0, 0, 0, 0]))
    assert j.distortion == () and "inverse_brown_conrady" in caplog.text


def test_intrinsics_from_real_pyrealsense2_object(rs):
    intr = rs.intrinsics()
    intr.width, intr.height, intr.ppx, intr.ppy, intr.fx, intr.fy = 8, 6, 3.5, 2.5, 10.0, 11.0
    intr.model, intr.coeffs = rs.distortion.brown_conrady, [0.0] * 5
    assert intrinsics_from_realsense(intr) == Intrinsics(10.0, 11.0, 3.5, 2.5, 8, 6)


def test_public_surface():
    assert set(rsmod.__all__) == {"BACKOFF_CAP_S", "COLOR_FORMATS", "RealSenseSource",
                                  "frame_from_arrays", "intrinsics_from_realsense"}
    assert all(hasattr(rsmod, n) for n in rsmod.__all__)
    assert issubclass(RealSenseSource, rsmod.FrameSource)
