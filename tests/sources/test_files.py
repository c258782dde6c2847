import cv2
import numpy as np
import pytest

from deixis.errors import InputError
from deixis.io.cameras import save_camera
from deixis.sources.files import ImageFolderSource, IslSource
from deixis.synth import render_pointing_scene


@pytest.fixture
def folder(tmp_path):
    (tmp_path / "color").mkdir()
    (tmp_path / "depth").mkdir()
    frames = [render_pointing_scene(seed=[4, i]).frame for i in range(3)]
    for i, f in enumerate(frames):
        cv2.imwrite(str(tmp_path / "color" / f"f{i:03d}.png"), cv2.cvtColor(f.color, cv2.COLOR_RGB2BGR))
        cv2.imwrite(str(tmp_path / "depth" / f"f{i:03d}.png"), np.round(f.depth * 1000).astype(np.uint16))
    save_camera(frames[0].camera, tmp_path / "camera.json")
    (tmp_path / "timestamps.txt").write_text("f000 10.0\nf001 10.033\nf002 10.066\n")
    return tmp_path, frames


def test_image_folder_round_trip(folder):
    d, frames = folder
    items = list(ImageFolderSource(d))
    assert [i.timestamp for i in items] == [10.0, 10.033, 10.066]
    assert np.array_equal(items[1].frame.color, frames[1].color)
    assert np.abs(items[1].frame.depth - frames[1].depth).max() < 6e-4
    assert ImageFolderSource(d).length == 3 and ImageFolderSource(d, start=2).length == 1


def test_unreadable_frame_is_an_error_item(folder):
    d, _ = folder
    (d / "depth" / "f001.png").write_bytes(b"")
    items = list(ImageFolderSource(d))
    assert items[1].frame is None and "empty" in items[1].error
    assert items[2].frame is not None


@pytest.mark.parametrize(
    ("setup", "match"),
    [
        (lambda d: (d / "timestamps.txt").write_text("f000 10.0\nf001 9.0\nf002 11\n"), "out of order"),
        (lambda d: (d / "timestamps.txt").write_text("f000 10.0\n"), "no timestamp for f001"),
        (lambda d: (d / "camera.json").unlink(), "no camera.json"),
    ],
)
def test_folder_errors(folder, setup, match):
    d, _ = folder
    setup(d)
    with pytest.raises(InputError, match=match):
        ImageFolderSource(d)


def test_isl_source(tmp_path):
    from deixis.synth.dataset import write_synth_dataset

    write_synth_dataset(tmp_path, count=3, seed=1)
    items = list(IslSource(tmp_path))
    assert len(items) == 3 and all(i.frame is not None for i in items)
    assert items[0].meta["hand_box"] is not None


def test_prefetch_keeps_order_and_reraises():
    from deixis.sources.base import SourceItem, prefetch

    items = [SourceItem(i, i * 0.1, None) for i in range(20)]
    assert [x.index for x in prefetch(iter(items), depth=3)] == list(range(20))

    def broken():
        yield items[0]
        raise OSError("disk gone")

    got = []
    with pytest.raises(OSError, match="disk gone"):
        for x in prefetch(broken()):
            got.append(x.index)
    assert got == [0]


def test_an_azure_kinect_folder_is_registered_to_colour(sample_data, tmp_path):
    """A folder of an unregistered sensor's images (the real Azure Kinect capture: 640x576 depth,
    1280x720 colour, its factory calibration.json) gives frames in the colour camera."""
    import json as _json
    import shutil

    from deixis.cli import main
    from deixis.io.cameras import load_camera
    from deixis.sources.files import ImageFolderSource

    src, rec_dir = sample_data / "azure-kinect-capture", tmp_path / "rec"
    (rec_dir / "color").mkdir(parents=True)
    (rec_dir / "depth").mkdir()
    shutil.copy(src / "derived_color_1280x720.png", rec_dir / "color" / "000000.png")
    shutil.copy(src / "derived_depth_640x576_mm_uint16.png", rec_dir / "depth" / "000000.png")
    shutil.copy(src / "calibration.json", rec_dir / "camera.json")
    cam = load_camera(rec_dir / "camera.json")
    item = next(iter(ImageFolderSource(rec_dir)))
    assert item.frame is not None, item.error
    f = item.frame
    assert f.depth.shape == (720, 1280) and f.camera.intrinsics is not cam.intrinsics
    assert f.camera.intrinsics.shape == cam.color_intrinsics.shape and f.camera.depth_encoding == "z"
    assert 0.3 < float(np.mean(f.depth > 0)) < 1.0  # most of the colour image has depth
    # and the CLI runs on it (no people in this capture: no rays, but no dropped frame)
    out = tmp_path / "frames.jsonl"
    assert main(["run", str(rec_dir), "--frames-out", str(out), "--quiet"]) == 0
    rec = _json.loads(out.read_text().splitlines()[0])
    assert not rec.get("error") and rec["rays"] == []
