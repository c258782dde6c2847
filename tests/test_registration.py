import numpy as np
import pytest

from deixis.camera import Intrinsics, project_points
from deixis.errors import InputError
from deixis.io.azure_kinect import load_azure_kinect_calibration
from deixis.io.images import read_depth
from deixis.registration import register_depth_to_color, unproject_pixels


def test_identity_registration_is_lossless():
    intr = Intrinsics(500, 500, 319.5, 239.5, 640, 480)
    rng = np.random.default_rng(0)
    d = rng.uniform(1, 3, intr.shape).astype(np.float32)
    out = register_depth_to_color(d, intr, intr, np.eye(4))
    assert np.allclose(out, d, atol=1e-5)


def test_translation_shifts_by_disparity():
    intr = Intrinsics(500, 500, 319.5, 239.5, 640, 480)
    d = np.full(intr.shape, 2.0, np.float32)
    t = np.eye(4)
    t[0, 3] = 0.04  # colour camera 4 cm to the left: points move +x by 4 cm -> +10 px
    out = register_depth_to_color(d, intr, intr, t)
    assert (out[:, :10] == 0).all() and (out[:, 12:] == pytest.approx(2.0))


def test_unproject_undistorts():
    intr = Intrinsics(500, 500, 320, 240, 640, 480, distortion=(0.1, 0.01, 0, 0, 0))
    pts = np.array([[0.3, -0.2, 1.0], [-0.5, 0.4, 1.0]])
    uv = project_points(pts, intr)
    xy = unproject_pixels(uv[:, 0], uv[:, 1], intr)
    assert np.allclose(xy, pts[:, :2], atol=1e-5)


def test_bad_inputs():
    intr = Intrinsics(500, 500, 319.5, 239.5, 640, 480)
    with pytest.raises(InputError, match="like the depth camera"):
        register_depth_to_color(np.zeros((10, 10), np.float32), intr, intr, np.eye(4))
    with pytest.raises(InputError, match="depth2color"):
        register_depth_to_color(np.zeros(intr.shape, np.float32), intr, intr, np.ones((4, 4)))


def test_azure_kinect_real_capture(sample_data):
    """Real Azure Kinect calibration and depth: mode intrinsics and a consistent registration."""
    folder = sample_data / "azure-kinect-capture"
    cam = load_azure_kinect_calibration(folder / "calibration.json")
    di, ci = cam.intrinsics, cam.color_intrinsics
    # SOURCE.txt's hand conversion: depth fx~504.6 cx~332.8 cy~304.8; colour fx~611.8 cx~639.2
    assert (di.fx, di.cx, di.cy) == pytest.approx((504.6, 332.8, 304.8), abs=0.1)
    assert (ci.fx, ci.fy, ci.cy) == pytest.approx((611.8, 611.9, 365.8), abs=0.1)
    assert ci.cx == pytest.approx(639.2, abs=0.15)
    assert np.linalg.norm(cam.depth2color[:3, 3]) == pytest.approx(0.032, abs=0.001)
    depth = read_depth(folder / "derived_depth_640x576_mm_uint16.png", cam.depth_scale)
    reg = register_depth_to_color(depth, di, ci, cam.depth2color)
    assert reg.shape == (720, 1280)
    valid = reg > 0
    assert valid.mean() > 0.5
    # consistency: registered points projected back into the depth image read the same depth
    v, u = np.nonzero(valid)
    sel = np.random.default_rng(0).choice(len(u), 2000, replace=False)
    xy = unproject_pixels(u[sel], v[sel], ci)
    pc = np.c_[xy * reg[v[sel], u[sel], None], reg[v[sel], u[sel]]]
    pd = (pc - cam.depth2color[:3, 3]) @ cam.depth2color[:3, :3]
    uvd = np.rint(project_points(pd, di)).astype(int)
    ok = (uvd[:, 0] >= 0) & (uvd[:, 0] < 640) & (uvd[:, 1] >= 0) & (uvd[:, 1] < 576)
    back = depth[uvd[ok, 1], uvd[ok, 0]]
    good = back > 0
    rel = np.abs(back[good] - pd[ok][good, 2]) / back[good]
    assert np.median(rel) < 0.01


def test_register_to_color_camera_on_the_real_capture(sample_data):
    # the colour camera a registered frame is in: colour intrinsics, z, cam2world of the colour
    # sensor; a point of the colour frame reaches the same world point through both cameras
    from deixis.io.cameras import load_camera
    from deixis.registration import register_to_color_camera

    folder = sample_data / "azure-kinect-capture"
    cam = load_camera(folder / "calibration.json")  # the factory file, read as an Azure Kinect's
    assert cam.intrinsics.shape == (576, 640) and cam.color_intrinsics.shape == (720, 1280)
    depth = read_depth(folder / "derived_depth_640x576_mm_uint16.png", cam.depth_scale)
    reg, ccam = register_to_color_camera(depth, cam)
    assert reg.shape == (720, 1280) and ccam.intrinsics is cam.color_intrinsics
    assert np.array_equal(reg, register_depth_to_color(depth, cam.intrinsics, cam.color_intrinsics, cam.depth2color))
    p_color = np.array([0.1, -0.2, 1.5])
    p_depth = np.linalg.inv(cam.depth2color) @ np.r_[p_color, 1.0]
    assert np.allclose(ccam.cam2world @ np.r_[p_color, 1.0], cam.cam2world @ p_depth)
    # the mug in front of the wall (SOURCE.txt: a mug on a desk in front of a window)
    mug, wall = reg[450:600, 320:480], reg[150:300, 600:700]
    assert 0 < np.median(mug[mug > 0]) < np.median(wall[wall > 0])
