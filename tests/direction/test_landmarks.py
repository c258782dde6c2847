"""The index finger from 2D landmarks lifted with depth."""

import numpy as np

from deixis.camera import Intrinsics
from deixis.direction.landmarks import index_finger_ray

INTR = Intrinsics(600.0, 600.0, 320.0, 240.0, 640, 480)


def _hand(direction, z=2.0, mcp_uv=(300.0, 200.0), finger_m=0.08):
    """Landmark pixels and camera-aligned world landmarks of a finger along ``direction``."""
    d = np.asarray(direction, float) / np.linalg.norm(direction)
    mcp = np.array([(mcp_uv[0] - INTR.cx) / INTR.fx * z, (mcp_uv[1] - INTR.cy) / INTR.fy * z, z])
    tip = mcp + finger_m * d
    px = np.zeros((21, 2))
    world = np.zeros((21, 3))
    for i, p in ((5, mcp), (8, tip), (0, mcp - 0.08 * d)):
        px[i] = [INTR.fx * p[0] / p[2] + INTR.cx, INTR.fy * p[1] / p[2] + INTR.cy]
        world[i] = p - mcp
    return px, world


def test_finger_direction_in_and_out_of_the_image():
    depth = np.full((480, 640), 2.0, np.float32)
    for d in ([1.0, 0.0, 0.0], [0.6, -0.6, -0.5], [-0.3, -0.9, 0.3]):
        px, world = _hand(d)
        r = index_finger_ray(px, world, depth, INTR)
        d = np.asarray(d) / np.linalg.norm(d)
        assert np.degrees(np.arccos(np.clip(r.direction_cam @ d, -1, 1))) < 4.0
        assert abs(r.origin_cam[2] - 2.0) < 1e-6
    # without 3D landmarks the finger is taken in the image plane
    px, _ = _hand([0.0, -1.0, 0.0])
    r = index_finger_ray(px, None, depth, INTR)
    assert np.allclose(r.direction_cam, [0, -1, 0], atol=0.02)


def test_short_or_missing_fingers():
    depth = np.full((480, 640), 2.0, np.float32)
    px, world = _hand([0.0, 0.0, -1.0])  # end-on: a dot in the image
    assert index_finger_ray(px, world, depth, INTR) is None
    px, world = _hand([1.0, 0.0, -2.0])  # foreshortened: larger sigma
    r = index_finger_ray(px, world, depth, INTR)
    assert r is not None and r.sigma_deg > 12.0
    assert index_finger_ray(None, None, depth, INTR) is None
    assert index_finger_ray(*_hand([1.0, 0.0, 0.0]), np.zeros((480, 640), np.float32), INTR) is None
