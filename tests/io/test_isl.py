import numpy as np
import pytest

from deixis.errors import InputError, OutputExistsError
from deixis.io.isl import (
    ISL_CAMERA,
    list_isl_ids,
    read_gesture_set,
    read_isl,
    read_isl_sample,
    write_isl_sample,
)
from deixis.synth import render_pointing_scene
from deixis.synth.dataset import sample_meta


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    d = tmp_path_factory.mktemp("isl")
    samples = [render_pointing_scene(seed=[3, i]) for i in range(3)]
    for i, s in enumerate(samples):
        h = s.truth.hand
        write_isl_sample(d, i, s.frame, h.hand_point, h.direction, h.hand_box, sample_meta(s))
    return d, samples


def test_round_trip(written):
    d, samples = written
    assert list_isl_ids(d) == [0, 1, 2]
    back = list(read_isl(d))
    for s, b in zip(samples, back, strict=True):
        h = s.truth.hand
        assert b.frame.camera.depth_encoding == "range"
        assert b.frame.camera.intrinsics == ISL_CAMERA.intrinsics
        assert np.allclose(b.direction, h.direction, atol=1e-5)
        assert np.allclose(b.hand_point, h.hand_point, atol=1e-5)
        assert b.hand_box == h.hand_box
        assert np.array_equal(b.frame.color, s.frame.color)
        # range in millimetres back to z: within the PNG's 1 mm quantisation
        valid = s.frame.depth > 0
        assert np.abs(b.frame.depth_z[valid] - s.frame.depth[valid]).max() < 1.5e-3
        assert b.person_box == s.truth.person_box and b.meta["band"] == h.band
        assert np.allclose(b.human_center, s.truth.people[0].center)


def test_reference_reading_convention(tmp_path):
    """The stored value is the distance along the ray: z = p / sqrt(x'^2 + y'^2 + 1)."""
    import cv2

    for sub in ("annot", "depth_images", "rgb_images"):
        (tmp_path / sub).mkdir()
    (tmp_path / "annot" / "img7.txt").write_text("0.1 0.2 1.5\n0 0 1\n10 20 30 40\n")
    depth = np.full((480, 640), 2000, np.uint16)
    cv2.imwrite(str(tmp_path / "depth_images" / "depth7.png"), depth)
    cv2.imwrite(str(tmp_path / "rgb_images" / "rgb7.png"), np.zeros((480, 640, 3), np.uint8))
    s = read_isl_sample(tmp_path, 7)
    xp, yp = (0 - 319.5) / 525.0, (0 - 239.5) / 525.0
    assert s.frame.depth_z[0, 0] == pytest.approx(2.0 / np.sqrt(xp * xp + yp * yp + 1), rel=1e-5)
    assert s.frame.depth_z[240, 320] == pytest.approx(2.0, rel=1e-4)
    assert s.meta == {} and s.person_box is None


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("0.1 0.2\n0 0 1\n1 2 3 4\n", "line 1: expected 3 numbers"),
        ("0.1 0.2 0.3\n0 0 0\n1 2 3 4\n", "line 2: the direction must not be zero"),
        ("0.1 0.2 0.3\n0 0 1\n1 2 3\n", "line 3: expected 4 numbers"),
        ("0.1 0.2 0.3\n0 0 nan\n1 2 3 4\n", "line 2: direction dx dy dz must be finite"),
        ("0.1 0.2 0.3\n0 0 1\n5 2 3 4\n", "right > left"),
        ("0.1 0.2 0.3\n", "expected 3 lines"),
    ],
)
def test_bad_annotations(written, tmp_path, text, match):
    import shutil

    d, _ = written
    copy = tmp_path / "copy"
    shutil.copytree(d, copy)
    (copy / "annot" / "img1.txt").write_text(text)
    with pytest.raises(InputError, match=match):
        read_isl_sample(copy, 1)
    # a long run records the bad sample and goes on
    assert [s.sample_id for s in read_isl(copy, skip_bad=True)] == [0, 2]


def test_missing_folders(tmp_path):
    with pytest.raises(InputError, match="does not exist"):
        list_isl_ids(tmp_path / "nope")
    with pytest.raises(InputError, match="missing the annot/ folder"):
        list_isl_ids(tmp_path)


def test_no_overwrite(written):
    d, samples = written
    s = samples[0]
    h = s.truth.hand
    with pytest.raises(OutputExistsError, match="exists"):
        write_isl_sample(d, 0, s.frame, h.hand_point, h.direction, h.hand_box)


def test_gesture_set_layout(tmp_path):
    import cv2

    img = np.zeros((8, 8, 3), np.uint8)
    for split in ("train", "test"):
        for label in ("pointing", "non_pointing"):
            (tmp_path / split / label).mkdir(parents=True)
            cv2.imwrite(str(tmp_path / split / label / "a.png"), img)
    crops = read_gesture_set(tmp_path)
    assert len(crops) == 4
    assert {(c.split, c.label) for c in crops} == {("train", 1), ("train", 0), ("test", 1), ("test", 0)}
    with pytest.raises(InputError, match="expected images in pointing/"):
        read_gesture_set(tmp_path / "train" / "pointing")
