import json

import numpy as np
import pytest

from deixis.camera import (
    Camera,
    Intrinsics,
    points_from_depth,
    project_points,
    range_from_z,
    transform_points,
    z_from_range,
)
from deixis.errors import InputError
from deixis.io.cameras import camera_from_camera_info, camera_from_dict, load_camera, save_camera

PLAIN = {"fx": 525.0, "fy": 525.0, "cx": 319.5, "cy": 239.5, "width": 640, "height": 480,
         "depth_scale": 0.001, "depth_encoding": "range"}


def test_plain_form_loads(tmp_path):
    p = tmp_path / "cam.json"
    p.write_text(json.dumps(PLAIN))
    cam = load_camera(p)
    assert cam.intrinsics.fx == 525.0 and cam.intrinsics.width == 640
    assert cam.depth_scale == 0.001 and cam.depth_encoding == "range"
    assert np.allclose(cam.cam2world, np.eye(4))


def test_depth_encoding_defaults_to_z():
    d = dict(PLAIN)
    del d["depth_encoding"]
    assert camera_from_dict(d).depth_encoding == "z"


@pytest.mark.parametrize("suffix", [".json", ".yaml"])
def test_save_load_round_trip(tmp_path, suffix):
    pose = np.eye(4)
    pose[:3, 3] = [1.0, 2.0, 0.7]
    cam = Camera(Intrinsics(600, 601, 320, 240, 640, 480, distortion=(0.1, -0.05, 0.001, 0.0, 0.01)),
                 depth_scale=0.000125, depth_encoding="z", cam2world=pose,
                 color_intrinsics=Intrinsics(900, 900, 640, 360, 1280, 720),
                 depth2color=np.eye(4))
    p = save_camera(cam, tmp_path / f"cam{suffix}")
    back = load_camera(p)
    assert back.intrinsics == cam.intrinsics
    assert back.color_intrinsics == cam.color_intrinsics
    assert np.allclose(back.cam2world, pose)
    assert back.depth_scale == 0.000125


def test_camera_info_dict():
    info = {"K": [525, 0, 319.5, 0, 525, 239.5, 0, 0, 1], "D": [0, 0, 0, 0, 0],
            "width": 640, "height": 480, "distortion_model": "plumb_bob"}
    cam = camera_from_camera_info(info)
    assert cam.intrinsics.cx == 319.5 and cam.intrinsics.distortion == ()
    assert camera_from_dict(info).intrinsics == cam.intrinsics


@pytest.mark.parametrize(
    ("change", "match"),
    [
        ({"fx": 0}, "fx must be a finite number > 0"),
        ({"fy": -5.0}, "fy must be a finite number > 0"),
        ({"fx": "big"}, "fx must be a number"),
        ({"width": 0}, "width must be a whole number"),
        ({"cx": float("nan")}, "cx must be finite"),
        ({"depth_encoding": "disparity"}, "depth_encoding must be one of"),
        ({"depth_scale": 0}, "depth_scale must be a finite number > 0"),
        ({"focal": 1}, "unknown key"),
        ({"cam2world": [[1, 0], [0, 1]]}, r"cam2world must have shape \(4, 4\)"),
    ],
)
def test_bad_camera_dicts(change, match):
    d = dict(PLAIN)
    d.update(change)
    with pytest.raises(InputError, match=match):
        camera_from_dict(d)


def test_missing_keys_named():
    with pytest.raises(InputError, match=r"missing key\(s\) \['cy', 'fy'\]"):
        camera_from_dict({"fx": 1, "cx": 1, "width": 4, "height": 4})


@pytest.mark.parametrize(
    ("content", "match"),
    [(None, "does not exist"), ("", "is empty"), ("{nope", "not valid JSON"), (b"\xff\xfe", "not UTF-8")],
)
def test_bad_camera_files(tmp_path, content, match):
    p = tmp_path / "cam.json"
    if isinstance(content, bytes):
        p.write_bytes(content)
    elif content is not None:
        p.write_text(content)
    with pytest.raises(InputError, match=match):
        load_camera(p)


def test_camera_file_directory(tmp_path):
    with pytest.raises(InputError, match="is a directory"):
        load_camera(tmp_path)


@pytest.mark.parametrize("encoding", ["z", "range"])
def test_back_projection_round_trip(intr, encoding):
    rng = np.random.default_rng(42)
    depth = rng.uniform(0.5, 4.5, intr.shape).astype(np.float32)
    depth[rng.random(intr.shape) < 0.1] = 0.0
    pts, uv = points_from_depth(depth, intr, encoding=encoding)
    assert len(pts) == int((depth > 0).sum())
    back = project_points(pts, intr)
    assert np.allclose(back, uv, atol=1e-6)
    r = np.linalg.norm(pts, axis=1)
    ref = depth[uv[:, 1], uv[:, 0]]
    if encoding == "range":
        assert np.allclose(r, ref, rtol=1e-6)
    else:
        assert np.allclose(pts[:, 2], ref, rtol=1e-6)


def test_range_z_conversions_invert(intr):
    rng = np.random.default_rng(1)
    z = rng.uniform(0.5, 4.0, intr.shape).astype(np.float32)
    assert np.allclose(z_from_range(range_from_z(z, intr), intr), z, rtol=1e-5)
    # the centre pixel ray is the optical axis: range == z there
    assert range_from_z(z, intr)[240, 320] == pytest.approx(z[240, 320], rel=1e-5)


def test_box_and_mask_restrict_points(intr):
    depth = np.ones(intr.shape, np.float32)
    mask = np.zeros(intr.shape, bool)
    mask[100:110, 200:205] = True
    pts, uv = points_from_depth(depth, intr, box_xyxy=(0, 0, 640, 105), mask=mask)
    assert len(pts) == 25
    assert uv[:, 1].max() == 104


def test_empty_depth_gives_no_points(intr):
    pts, uv = points_from_depth(np.zeros(intr.shape, np.float32), intr)
    assert pts.shape == (0, 3) and uv.shape == (0, 2)


def test_depth_shape_must_match(intr):
    with pytest.raises(InputError, match=r"depth must be \(H, W\) = \(480, 640\)"):
        points_from_depth(np.zeros((480, 641), np.float32), intr)


@pytest.mark.parametrize("dist", [
    (0.1, -0.02, 0.0, 0.0, 0.0),
    (0.1, -0.02, 0.003, -0.002),
    (0.2, -0.05, 0.001, 0.002, 0.01),
    # rational (an Azure Kinect's 8) and thin prism (12)
    (0.45, -2.6, 0.0008, -0.0003, 1.6, 0.33, -2.4, 1.5),
    (0.1, -0.02, 0.001, 0.002, 0.01, 0.05, -0.01, 0.002, 0.001, -0.0005, 0.0007, 0.0002),
    # the tilted sensor (14) goes through OpenCV itself
    (0.1, -0.02, 0.001, 0.002, 0.01, 0.05, -0.01, 0.002, 0.001, -0.0005, 0.0007, 0.0002, 0.01, -0.02),
])
def test_projection_with_distortion_matches_opencv(dist):
    import cv2

    intr = Intrinsics(500, 500, 320, 240, 640, 480, distortion=dist)
    rng = np.random.default_rng(3)
    pts = np.c_[rng.uniform(-1, 1, (500, 2)), rng.uniform(1, 3, 500)]
    uv = project_points(pts, intr)
    ref, _ = cv2.projectPoints(pts, np.zeros(3), np.zeros(3), intr.K, np.array(intr.distortion))
    assert np.abs(uv - ref.reshape(-1, 2)).max() < 1e-9
    behind = project_points(np.array([[0, 0, -1.0]]), intr)
    assert np.all(np.isnan(behind))


def test_transform_points_is_rigid():
    rng = np.random.default_rng(5)
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    if np.linalg.det(q) < 0:
        q[:, 0] *= -1
    m = np.eye(4)
    m[:3, :3] = q
    m[:3, 3] = [1, 2, 3]
    p = rng.normal(size=(10, 3))
    out = transform_points(p, m)
    assert np.allclose(np.linalg.norm(out[0] - out[1]), np.linalg.norm(p[0] - p[1]))
    assert np.allclose(transform_points(out, np.linalg.inv(m)), p)
