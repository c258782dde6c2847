"""A scene from depth: the dominant planes of a room (floor, walls, ceiling) found by RANSAC.

``fit_planes(depth_frames, camera)`` takes one or more depth images of the same view. Their
per-pixel median (valid readings only) drops most of what moves, such as people. The median is
back-projected on a grid of every ``step``-th pixel and moved into the world frame. Planes are
then found one after another by RANSAC: sample three points, keep the plane with the most
points within ``tol_m``, refit it by least squares to its inliers, keep the largest connected
image region of them (one surface, not every point near the plane), remove them, and go on. The
search stops when a plane holds fewer than ``min_share`` of the points. A region on a plane
already found (within 5 degrees and ``2 tol_m``: a wall cut in two by a person) joins it.

Each plane is named by its orientation against "up" (the world z axis of the camera's
``cam2world``, or the image's up when the camera has no pose):

- ``floor``: up-facing and below the camera;
- ``ceiling``: down-facing and above it;
- ``wall``, ``wall_2``, …: vertical (within ``vertical_tol_deg``);
- ``plane``, ``plane_2``, …: anything else, such as a slanted surface.

Every normal points toward the camera, so rays from the room hit the plane's front. The result
is a :class:`deixis.targets.Scene` with no targets, written as scene YAML. The user adds the
targets; ``panel_grid`` can place a grid of panels on a wall for a first try.

Example:
    >>> planes = fit_planes([depth_z], camera)  # doctest: +SKIP
    >>> [(p.name, p.inliers) for p in planes]  # doctest: +SKIP
"""

from __future__ import annotations

import logging
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from deixis.camera import Camera, backproject, transform_points
from deixis.errors import InputError

__all__ = ["FittedPlane", "fit_planes", "panel_grid", "room_planes", "scene_dict", "world_up"]

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class FittedPlane:
    """One plane found in the depth (world frame)."""

    name: str
    point: np.ndarray  # the inliers' centroid (m)
    normal: np.ndarray  # unit, toward the camera
    inliers: int
    share: float  # of all points
    rms_m: float  # inliers' distance from the plane
    extent_min: np.ndarray  # bounding box of the inliers (m)
    extent_max: np.ndarray


def _points(depth_frames: Sequence[np.ndarray], camera: Camera, step: int) -> tuple[np.ndarray, np.ndarray, tuple[int, int]]:
    if not depth_frames:
        raise InputError("fit_planes needs at least one depth image")
    stack = np.stack([np.asarray(d, np.float32) for d in depth_frames])
    if stack.ndim != 3:
        raise InputError(f"depth images must be (H, W) arrays of one size, got shape {stack.shape[1:]}")
    sub = stack[:, ::step, ::step]
    valid = sub > 0
    if len(depth_frames) > 1:  # per-pixel median of the valid readings (NaN where none)
        cnt = valid.sum(axis=0)
        srt = np.sort(np.where(valid, sub, np.inf), axis=0)
        k = np.clip((cnt - 1) // 2, 0, None)
        med = np.take_along_axis(srt, k[None], axis=0)[0]
        med = np.where(cnt > 0, med, np.nan)
    else:
        med = np.where(valid[0], sub[0], np.nan)
    vs, us = np.mgrid[0 : stack.shape[1] : step, 0 : stack.shape[2] : step]
    ok = np.isfinite(med) & (med > 0)
    intr = camera.intrinsics
    z = med[ok].astype(np.float64)
    pts = backproject(np.stack([us[ok], vs[ok]], axis=1).astype(np.float64), z, intr)
    grid = np.stack([vs[ok] // step, us[ok] // step], axis=1)
    return transform_points(pts, camera.cam2world), grid, med.shape


def _largest_patch(grid: np.ndarray, inl: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    """The inliers of the largest 8-connected image region (a plane is one surface, not every
    point that happens to lie near it)."""
    import cv2

    img = np.zeros(shape, np.uint8)
    img[grid[inl, 0], grid[inl, 1]] = 1
    n, lab = cv2.connectedComponents(cv2.dilate(img, np.ones((3, 3), np.uint8)), connectivity=8)
    if n <= 2:
        return inl
    ids = lab[grid[:, 0], grid[:, 1]]
    sizes = np.bincount(ids[inl], minlength=n)
    sizes[0] = 0
    return np.asarray(inl & (ids == int(np.argmax(sizes))), dtype=bool)


def _ransac(pts: np.ndarray, tol: float, iters: int, rng: np.random.Generator) -> tuple[np.ndarray, float, np.ndarray]:
    n = len(pts)
    idx = rng.integers(0, n, size=(iters, 3))
    a, b, c = pts[idx[:, 0]], pts[idx[:, 1]], pts[idx[:, 2]]
    normals = np.cross(b - a, c - a)
    norms = np.linalg.norm(normals, axis=1)
    good = norms > 1e-6
    normals, a = normals[good] / norms[good, None], a[good]
    offsets = np.einsum("ij,ij->i", normals, a)
    best, best_count = 0, -1
    for chunk in range(0, len(normals), 64):  # (64, n) distance blocks keep memory flat
        d = np.abs(pts @ normals[chunk : chunk + 64].T - offsets[chunk : chunk + 64])
        counts = (d < tol).sum(axis=0)
        k = int(np.argmax(counts))
        if counts[k] > best_count:
            best, best_count = chunk + k, int(counts[k])
    inl = np.abs(pts @ normals[best] - offsets[best]) < tol
    for _ in range(2):  # least-squares refit to the inliers
        c0 = pts[inl].mean(axis=0)
        _, _, vt = np.linalg.svd(pts[inl] - c0, full_matrices=False)
        nrm = vt[2]
        inl = np.abs((pts - c0) @ nrm) < tol
    return nrm, float(c0 @ nrm), inl


def world_up(camera: Camera) -> np.ndarray:
    """"Up" in the frame planes are fitted in: world z when the camera has a pose (REP 103),
    else the image's up (-y in the OpenCV camera frame)."""
    has_pose = not np.allclose(camera.cam2world, np.eye(4))
    return np.array([0.0, 0.0, 1.0]) if has_pose else np.array([0.0, -1.0, 0.0])


def fit_planes(depth_frames: Sequence[np.ndarray], camera: Camera, *, max_planes: int = 4, step: int = 4,
               tol_m: float = 0.03, min_share: float = 0.05, iters: int = 600, vertical_tol_deg: float = 15.0,
               seed: int = 0) -> list[FittedPlane]:
    """The dominant planes of the view (see the module docstring), largest first."""
    pts, grid, shape = _points(depth_frames, camera, max(int(step), 1))
    total = len(pts)
    if total < 100:
        raise InputError(f"only {total} valid depth points: too few to find planes")
    rng = np.random.default_rng(seed)
    cam_pos = camera.cam2world[:3, 3]
    up = world_up(camera)
    out: list[FittedPlane] = []
    counts: dict[str, int] = {}
    rest, rest_grid = pts, grid
    cos_v = np.sin(np.radians(vertical_tol_deg))
    members: list[np.ndarray] = []  # each plane's inlier points, to refit a plane seen in pieces
    cos_same = np.cos(np.radians(5.0))
    for _ in range(3 * max_planes):  # pieces of one plane merged do not count
        if len(out) >= max_planes or len(rest) < 3 or len(rest) < min_share * total:
            break
        nrm, off, inl = _ransac(rest, tol_m, iters, rng)
        inl = _largest_patch(rest_grid, inl, shape)
        if inl.sum() < min_share * total:
            break
        if float(nrm @ cam_pos) - off < 0:  # normals face the camera
            nrm, off = -nrm, -off
        ip = rest[inl]
        c0 = ip.mean(axis=0)
        rest, rest_grid = rest[~inl], rest_grid[~inl]
        same = next((j for j, q in enumerate(out) if abs(float(nrm @ q.normal)) > cos_same
                     and abs(float((c0 - q.point) @ q.normal)) < 2 * tol_m), None)
        if same is not None:
            # another piece of a plane already found (a wall cut in two by a person in front of
            # it): one plane, refitted to both, not wall, wall_2, wall_3 on the same surface
            ip = np.vstack([members[same], ip])
            c0, nrm = ip.mean(axis=0), out[same].normal
        _, _, vt = np.linalg.svd(ip - c0, full_matrices=False)
        nrm = vt[2] if float(vt[2] @ nrm) >= 0 else -vt[2]
        rms = float(np.sqrt(np.mean(((ip - c0) @ nrm) ** 2)))
        if same is not None:
            q = out[same]
            out[same] = FittedPlane(q.name, c0, nrm, len(ip), len(ip) / total, rms, ip.min(axis=0), ip.max(axis=0))
            members[same] = ip
            log.info("plane %s: another piece, %d points in all", q.name, len(ip))
            continue
        cam_side = float((cam_pos - c0) @ up)
        upness = float(nrm @ up)
        if upness > np.cos(np.radians(vertical_tol_deg)) and cam_side > 0:
            base = "floor"
        elif upness < -np.cos(np.radians(vertical_tol_deg)) and cam_side < 0:
            base = "ceiling"
        elif abs(upness) < cos_v:
            base = "wall"
        else:
            base = "plane"
        counts[base] = counts.get(base, 0) + 1
        name = base if counts[base] == 1 else f"{base}_{counts[base]}"
        out.append(FittedPlane(name, c0, nrm, int(inl.sum()), float(inl.sum()) / total, rms,
                               ip.min(axis=0), ip.max(axis=0)))
        members.append(ip)
        log.info("plane %s: %d points (%.0f%%), rms %.3f m", name, inl.sum(), 100 * inl.sum() / total, rms)
    return out


def room_planes(planes: Sequence[FittedPlane]) -> tuple[list[FittedPlane], list[tuple[FittedPlane, str]]]:
    """The room's own surfaces, and the planes left out with why.

    Kept: floor, ceiling and walls. Left out: slanted planes (``plane``, ``plane_2``, ...) and a
    plane parallel to the largest wall more than 30 cm in front of it: a sofa, a table's side or
    people who stay put over the recording, which would catch every ray aimed past them.
    """
    keep = [p for p in planes if p.name.split("_")[0] in ("floor", "ceiling", "wall")]
    dropped = [(p, "neither floor, ceiling nor wall (slanted)") for p in planes if p not in keep]
    walls = [p for p in keep if p.name.startswith("wall")]
    if not walls:
        return keep, dropped
    back = max(walls, key=lambda p: p.inliers)
    out = []
    for p in keep:
        parallel = abs(float(p.normal @ back.normal)) > 0.9
        ahead = float(back.normal @ (p.point - back.point))
        if p is back or not (parallel and ahead > 0.3):
            out.append(p)
        else:
            dropped.append((p, f"parallel to {back.name} and {ahead:.2f} m in front of it (furniture or people)"))
    return out, dropped


def panel_grid(plane: FittedPlane, *, cols: int = 3, rows: int = 2, size_m: float = 0.6, gap_m: float = 0.3,
               prefix: str = "P", up: Sequence[float] | np.ndarray = (0.0, 0.0, 1.0)) -> list[dict[str, object]]:
    """``cols`` x ``rows`` square panels centred on a plane's inliers (scene-YAML target dicts).

    Columns run left to right as seen from the camera and rows top to bottom (``P1`` top left),
    with ``up`` the frame's up: pass :func:`world_up` of the camera the planes were fitted with
    (world z by default; the camera frame's up is -y).
    """
    n = plane.normal
    up_v = np.asarray(up, float) / np.linalg.norm(up)
    helper = up_v if abs(float(n @ up_v)) < 0.9 else np.roll(up_v, 1)  # a floor or ceiling: any in-plane axis
    u = np.cross(helper, n)
    u /= np.linalg.norm(u)
    v = np.cross(n, u)
    centre = (plane.extent_min + plane.extent_max) / 2
    centre = centre - ((centre - plane.point) @ n) * n  # onto the plane
    pitch = size_m + gap_m
    out: list[dict[str, object]] = []
    for r in range(rows):
        for c in range(cols):
            p = centre + (c - (cols - 1) / 2) * pitch * u + ((rows - 1) / 2 - r) * pitch * v
            out.append({"id": f"{prefix}{r * cols + c + 1}", "plane": plane.name,
                        "center": [round(float(x), 4) for x in p], "size": [size_m, size_m]})
    return out


def scene_dict(planes: Sequence[FittedPlane], targets: Sequence[dict[str, object]] = ()) -> dict[str, object]:
    """A scene-YAML mapping (``planes`` and ``targets``) of fitted planes."""
    return {"planes": [{"name": p.name, "point": [round(float(x), 4) for x in p.point],
                        "normal": [round(float(x), 5) for x in p.normal]} for p in planes],
            "targets": list(targets)}
