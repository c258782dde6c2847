"""Scene from depth: planes of a synthetic room exactly, and the real room's back and side walls."""

import numpy as np
import pytest

from deixis.camera import Camera, Intrinsics
from deixis.errors import InputError
from deixis.io.cameras import load_camera
from deixis.io.images import read_depth
from deixis.scene_fit import fit_planes, panel_grid, scene_dict
from deixis.targets import resolve_ray, scene_from_dict


def _room_depth(intr: Intrinsics, wall_z=3.0, floor_y=1.2) -> np.ndarray:
    """z of a wall at ``wall_z`` and a floor ``floor_y`` below the camera (camera frame, y down)."""
    v, u = np.mgrid[0 : intr.height, 0 : intr.width].astype(float)
    ry = (v - intr.cy) / intr.fy
    z = np.full(u.shape, wall_z)
    with np.errstate(divide="ignore"):
        zf = np.where(ry > 0, floor_y / np.maximum(ry, 1e-9), np.inf)
    return np.minimum(z, zf).astype(np.float32)


def test_synthetic_room_wall_and_floor():
    intr = Intrinsics(525.0, 525.0, 319.5, 239.5, 640, 480)
    cam = Camera(intr)
    rng = np.random.default_rng(0)
    d = _room_depth(intr) + rng.normal(0, 0.005, (480, 640)).astype(np.float32)
    planes = {p.name: p for p in fit_planes([d], cam)}
    assert {"wall", "floor"} <= set(planes)
    assert np.degrees(np.arccos(-planes["wall"].normal[2])) < 1.0  # facing the camera
    assert abs(planes["wall"].point[2] - 3.0) < 0.01
    assert np.degrees(np.arccos(-planes["floor"].normal[1])) < 1.0  # up is -y in the image
    assert abs(planes["floor"].point[1] - 1.2) < 0.01
    scene = scene_from_dict(scene_dict(list(planes.values()), panel_grid(planes["wall"], cols=2, rows=1)))
    res = resolve_ray(scene, np.zeros(3), np.array([0.0, 0.0, 1.0]), 0.05)
    assert res.plane == "wall"


def test_too_little_depth_is_an_error():
    cam = Camera(Intrinsics(525.0, 525.0, 319.5, 239.5, 640, 480))
    with pytest.raises(InputError, match="too few"):
        fit_planes([np.zeros((480, 640), np.float32)], cam)


def test_real_room_back_and_side_wall(sample_data):
    folder = sample_data / "realsense-two-people-pointing"
    cam = load_camera(folder / "camera.json")
    depths = [read_depth(p, cam.depth_scale) for p in sorted((folder / "depth").glob("*.png"))]
    planes = fit_planes(depths, cam)
    wall = planes[0]
    # the back wall: the largest plane, ~2.9-3 m away (SOURCE.txt: wall ~3 m), facing the camera
    # turned about 15 deg about the vertical, flat to ~1.5 cm
    assert wall.name == "wall" and wall.share > 0.1
    dist = float(abs(wall.normal @ wall.point))
    assert 2.6 < dist < 3.1, dist
    assert np.degrees(np.arccos(-wall.normal[2])) < 25
    assert wall.rms_m < 0.02
    side = [p for p in planes if p.name.startswith("wall") and abs(p.normal[0]) > 0.9]
    assert side, [(p.name, p.normal) for p in planes]  # the mirror-door wall on the right
    assert side[0].point[0] > 0.8


def test_panel_grid_columns_and_rows_as_the_camera_sees_them(sample_data):
    # the real room has no cam2world: up is the image's up (-y); 3x2 is 3 columns left to right
    # and 2 rows top to bottom (it was 2 columns of 3 when world z was taken as up)
    from deixis.scene_fit import world_up

    folder = sample_data / "realsense-two-people-pointing"
    cam = load_camera(folder / "camera.json")
    depths = [read_depth(p, cam.depth_scale) for p in sorted((folder / "depth").glob("*.png"))[:10]]
    wall = fit_planes(depths, cam)[0]
    assert world_up(cam).tolist() == [0.0, -1.0, 0.0]
    panels = panel_grid(wall, cols=3, rows=2, up=world_up(cam))
    c = np.array([p["center"] for p in panels])
    px = np.array([cam.intrinsics.fx * x / z + cam.intrinsics.cx for x, _, z in c])
    py = np.array([cam.intrinsics.fy * y / z + cam.intrinsics.cy for _, y, z in c])
    assert [p["id"] for p in panels] == ["P1", "P2", "P3", "P4", "P5", "P6"]
    assert px[0] < px[1] < px[2] and px[3] < px[4] < px[5]  # columns left to right in the image
    assert np.all(py[:3] < py[3:].min())  # the first row above the second
    # a world frame with z up (a camera with a pose): the same layout against world z
    rot = np.array([[1.0, 0, 0, 0], [0, 0, 1, 0], [0, -1, 0, 0], [0, 0, 0, 1]])  # camera -> world: y down -> -z
    assert world_up(Camera(cam.intrinsics, cam2world=rot)).tolist() == [0.0, 0.0, 1.0]


def test_a_wall_cut_in_two_by_a_person_is_one_plane():
    # a person-wide slab 1 m in front of the wall from top to bottom cuts the wall into a left
    # and a right region; each was its own plane (wall, wall_2 on one surface)
    intr = Intrinsics(525.0, 525.0, 319.5, 239.5, 640, 480)
    d = _room_depth(intr)
    d[:, 260:380] = 2.0  # the slab: 120 px, ~0.46 m wide at 2 m
    d += np.random.default_rng(1).normal(0, 0.005, d.shape).astype(np.float32)
    planes = fit_planes([d], Camera(intr), max_planes=4)
    walls = [p for p in planes if abs(p.normal[2]) > 0.99 and abs(p.point[2] - 3.0) < 0.05]
    assert len(walls) == 1, [(p.name, p.point.round(2).tolist()) for p in planes]
    wall = walls[0]
    assert wall.extent_min[0] < -1.0 and wall.extent_max[0] > 1.0  # both sides of the slab
    assert np.degrees(np.arccos(-wall.normal[2])) < 1.0 and wall.rms_m < 0.01
