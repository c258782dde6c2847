import numpy as np
import pytest

from deixis.camera import Camera, Intrinsics
from deixis.errors import InputError, InputTypeError
from deixis.frame import Box, RGBDFrame, check_box


def _frame(color_shape=(480, 640, 3), depth_shape=(480, 640), dtype=np.float32, cam=None):
    cam = cam or Camera(Intrinsics(525, 525, 319.5, 239.5, 640, 480))
    return RGBDFrame(np.zeros(color_shape, np.uint8), np.zeros(depth_shape, dtype), cam)


def test_valid_frame():
    f = _frame()
    assert f.shape == (480, 640)
    assert f.depth_z is f.depth  # z encoding: no conversion


def test_depth_color_mismatch_message():
    with pytest.raises(InputError, match=r"depth must be \(H, W\) like color \(480, 640\), got \(480, 641\)"):
        _frame(depth_shape=(480, 641))


def test_depth_dtype_message():
    with pytest.raises(InputTypeError, match="float32"):
        _frame(dtype=np.uint16)


def test_color_shape_message():
    with pytest.raises(InputError, match=r"color must have shape \(H, W, 3\)"):
        _frame(color_shape=(480, 640, 4))


def test_camera_size_mismatch():
    cam = Camera(Intrinsics(525, 525, 319.5, 239.5, 320, 240))
    with pytest.raises(InputError, match="camera intrinsics are for"):
        _frame(cam=cam)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -1.0])
def test_depth_values_checked(bad):
    cam = Camera(Intrinsics(525, 525, 319.5, 239.5, 640, 480))
    d = np.zeros((480, 640), np.float32)
    d[3, 3] = bad
    with pytest.raises(InputError, match="depth must"):
        RGBDFrame(np.zeros((480, 640, 3), np.uint8), d, cam)


def test_range_depth_converted_to_z():
    cam = Camera(Intrinsics(525, 525, 319.5, 239.5, 640, 480), depth_encoding="range")
    d = np.full((480, 640), 2.0, np.float32)
    f = RGBDFrame(np.zeros((480, 640, 3), np.uint8), d, cam)
    assert f.depth_z[0, 0] < 2.0 and f.depth_z[240, 320] == pytest.approx(2.0, rel=1e-5)


@pytest.mark.parametrize(
    ("box", "match"),
    [
        ((10, 10, 10, 20), "x1 > x0"),
        ((10, 30, 20, 20), "y1 > y0"),
        ((700, 10, 800, 20), "lies outside the image"),
        ((1, 2, 3), "4 numbers"),
        (("a", 1, 2, 3), "4 numbers"),
        ((0, 0, float("nan"), 5), "finite"),
    ],
)
def test_bad_boxes(box, match):
    with pytest.raises(InputError, match=match):
        check_box(box, 640, 480)


def test_box_clipped_and_parsed():
    b = check_box(Box.parse("-5, 10, 650, 30"), 640, 480)
    assert b.xyxy == (0, 10, 640, 30)
    assert Box.from_xyxy([1.2, 2.7, 3.1, 4.0]).xyxy == (1, 2, 4, 4)
