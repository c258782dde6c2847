import cv2
import numpy as np
import pytest

from deixis.errors import InputError
from deixis.io.images import depth_to_metres, read_color, read_depth, write_depth_png


def test_depth_png_round_trip(tmp_path):
    d = np.array([[0.0, 1.234], [4.5, 0.5]], np.float32)
    p = write_depth_png(tmp_path / "d.png", d)
    back = read_depth(p, 0.001)
    assert back.dtype == np.float32 and np.allclose(back, d, atol=5e-4)


def test_sr305_eighth_millimetres(sample_data):
    folder = sample_data / "sr305-depth-hands" / "20210326-230536"
    files = sorted(folder.glob("*.png"))
    assert files, "no SR305 frames"
    d = read_depth(files[0], 0.000125)
    assert d.shape == (480, 640)
    hand = d[(d > 0.45) & (d < 1.0)]
    assert hand.size > 1000  # hands at ~490-960 mm per the data's readme


@pytest.mark.parametrize(
    ("make", "match"),
    [
        (lambda p: cv2.imwrite(str(p), np.zeros((4, 4), np.uint8)), "is 8-bit"),
        (lambda p: cv2.imwrite(str(p), np.zeros((4, 4, 3), np.uint16)), "one channel"),
        (lambda p: p.write_bytes(b""), "empty"),
        (lambda p: p.write_bytes(b"\x89PNG\r\n\x1a\nnot really"), "could not be decoded"),
    ],
)
def test_bad_depth_files(tmp_path, make, match):
    p = tmp_path / "d.png"
    make(p)
    with pytest.raises(InputError, match=match):
        read_depth(p)


def test_missing_and_directory(tmp_path):
    with pytest.raises(InputError, match="does not exist"):
        read_depth(tmp_path / "nope.png")
    with pytest.raises(InputError, match="is a directory"):
        read_color(tmp_path)


def test_npy_depth(tmp_path):
    np.save(tmp_path / "m.npy", np.array([[1.5, np.nan], [-1, 2]], np.float32))
    d = read_depth(tmp_path / "m.npy")
    assert d.tolist() == [[1.5, 0.0], [0.0, 2.0]]
    np.save(tmp_path / "mm.npy", np.array([[1500]], np.uint16))
    assert read_depth(tmp_path / "mm.npy", 0.001)[0, 0] == pytest.approx(1.5)


def test_color_channels(tmp_path):
    bgr = np.zeros((2, 2, 3), np.uint8)
    bgr[..., 2] = 200  # red in BGR
    cv2.imwrite(str(tmp_path / "c.png"), bgr)
    rgb = read_color(tmp_path / "c.png")
    assert rgb[0, 0].tolist() == [200, 0, 0]
    cv2.imwrite(str(tmp_path / "g.png"), np.full((2, 2), 7, np.uint8))
    assert read_color(tmp_path / "g.png").shape == (2, 2, 3)


def test_real_jpeg(sample_data):
    img = read_color(sample_data / "tfjs-hands-pose" / "hands.jpg")
    assert img.shape == (382, 720, 3) and img.dtype == np.uint8


def test_depth_to_metres_rejects_bad_scale():
    with pytest.raises(InputError, match="depth_scale"):
        depth_to_metres(np.ones((2, 2)), 0.0)


def test_depth_in_the_wrong_unit_is_refused(sample_data, tmp_path):
    # a real D435 frame (uint16 millimetres, people at 2.2-2.4 m, the wall at 3 m) written the
    # ways a user gets the unit wrong: each would give rays 1000 times too short or too long
    mm = cv2.imread(str(sample_data / "realsense-two-people-pointing" / "depth" / "00025.png"), cv2.IMREAD_UNCHANGED)
    ok = read_depth(sample_data / "realsense-two-people-pointing" / "depth" / "00025.png", 0.001)
    assert 2.0 < float(np.median(ok[ok > 0])) < 3.5
    cv2.imwrite(str(tmp_path / "metres.png"), np.round(mm / 1000).astype(np.uint16))  # metres in a 16-bit PNG
    with pytest.raises(InputError, match=r"metres.png: median depth 0.00[23] m \(raw units x depth_scale 0.001\); "
                                         r"expected 0.05-50 m .*is the file in metres"):
        read_depth(tmp_path / "metres.png", 0.001)
    with pytest.raises(InputError, match=r"median depth 2\d\d\d m \(raw units x depth_scale 1\).*too large"):
        read_depth(sample_data / "realsense-two-people-pointing" / "depth" / "00025.png", 1.0)
    cv2.imwrite(str(tmp_path / "mm.tiff"), mm.astype(np.float32))  # millimetres as float
    with pytest.raises(InputError, match=r"mm.tiff: median depth 2\d\d\d m \(float values read as metres\)"):
        read_depth(tmp_path / "mm.tiff")
    np.save(tmp_path / "mm.npy", mm.astype(np.float32))
    with pytest.raises(InputError, match=r"mm.npy: median depth 2\d\d\d m"):
        read_depth(tmp_path / "mm.npy")
    np.save(tmp_path / "m.npy", (mm / 1000).astype(np.float32))  # float metres: right
    assert np.allclose(read_depth(tmp_path / "m.npy"), ok, atol=1e-6)
    # no readings at all, or a few: nothing to judge the unit by
    assert not read_depth(write_depth_png(tmp_path / "zero.png", np.zeros((480, 640), np.float32))).any()
