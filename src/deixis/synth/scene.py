"""Seeded synthetic RGB-D scenes of people pointing, with exact ground truth.

A scene has a depth camera on a robot (0.74 m high by default, as in the seed's data set),
people standing on a floor in front of a wall, clutter objects, and for each pointing hand the
exact finger direction. :func:`sample_scene` (in :mod:`deixis.synth.sampling`) draws a scene
with the seed's variations; :func:`render` casts rays, adds sensor artefacts, shades a colour
image and measures the ground truth.

Example:
    >>> s = render_pointing_scene(seed=1)
    >>> s.frame.depth.shape, s.truth.hands[0].form in ("one_finger", "flat")
    ((480, 640), True)
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np

from deixis.camera import backproject, project_points, transform_directions, transform_points
from deixis.frame import Box, RGBDFrame
from deixis.synth.body import PersonModel, build_person
from deixis.synth.primitives import Box3, Capsule, Ellipsoid, Plane3, Shape, Sphere, raycast
from deixis.synth.sampling import (
    BANDS,
    PersonSpec,
    SceneSpec,
    camera_pose,
    distance_band,
    sample_scene,
)
from deixis.synth.sensor import apply_depth_noise
from deixis.synth.truth import HandTruth, PersonTruth, SynthSample, SynthTruth
from deixis.synth.variation import hand_factors

__all__ = [
    "BANDS",
    "HandTruth",
    "PersonSpec",
    "PersonTruth",
    "SceneSpec",
    "SynthSample",
    "SynthTruth",
    "camera_pose",
    "distance_band",
    "render",
    "render_pointing_scene",
    "sample_scene",
]


def _unit(v: np.ndarray) -> np.ndarray:
    result: np.ndarray = v / np.linalg.norm(v)
    return result


def _world_shapes(spec: SceneSpec) -> tuple[list[tuple[Shape, str, tuple[float, float, float]]], list[PersonModel]]:
    shapes: list[tuple[Shape, str, tuple[float, float, float]]] = []
    models = []
    for p in spec.people:
        model = build_person(p.person, p.position, p.yaw_rad, p.arms, scale=p.scale, shirt=p.shirt,
                             rng=np.random.default_rng(p.person + 7))
        models.append(model)
        shapes.extend((bp.shape, f"p{p.person}/{bp.part}", bp.color) for bp in model.parts)
    for kind, center, rot, half, color in spec.clutter:
        name = "occluder" if kind.startswith("occluder_") else "clutter"
        kind = kind.removeprefix("occluder_")
        if kind == "box":
            shapes.append((Box3(center, rot, half), name, color))
        elif kind == "ellipsoid":
            shapes.append((Ellipsoid(center, rot, half), name, color))
        else:
            shapes.append((Sphere(center, float(half[0])), name, color))
    shapes.append((Plane3(np.array([0, 0, 0.0]), np.array([0, 0, 1.0])), "floor", spec.floor_color))
    shapes.append((Plane3(np.array([spec.wall_x_m, 0, 0]), np.array([-1.0, 0, 0])), "wall", spec.wall_color))
    if spec.side_wall_y_m is not None:
        shapes.append((Plane3(np.array([0, spec.side_wall_y_m, 0]), np.array([0, -1.0, 0])), "wall",
                       (spec.wall_color[0] * 0.9, spec.wall_color[1] * 0.9, spec.wall_color[2] * 0.9)))
    return shapes, models


def _to_camera(shape: Shape, world2cam: np.ndarray) -> Shape:
    r, t = world2cam[:3, :3], world2cam[:3, 3]
    if isinstance(shape, Plane3):
        return Plane3(r @ shape.point + t, r @ shape.normal)
    if isinstance(shape, Sphere):
        return Sphere(r @ shape.center + t, shape.radius)
    if isinstance(shape, Ellipsoid):
        return Ellipsoid(r @ shape.center + t, r @ shape.rotation, shape.semi_axes)
    if isinstance(shape, Box3):
        return Box3(r @ shape.center + t, r @ shape.rotation, shape.half_extents)
    if isinstance(shape, Capsule):
        return Capsule(r @ shape.a + t, r @ shape.b + t, shape.radius)
    raise TypeError(f"unknown shape {type(shape).__name__}")


def _bbox(mask: np.ndarray, margin: float = 0.0) -> Box | None:
    rows = np.flatnonzero(mask.any(axis=1))
    if rows.size == 0:
        return None
    cols = np.flatnonzero(mask.any(axis=0))
    b = Box(int(cols[0]), int(rows[0]), int(cols[-1]) + 1, int(rows[-1]) + 1)
    if margin:
        b = b.expand(margin)
    return b.clip(mask.shape[1], mask.shape[0])


def render(spec: SceneSpec, *, noise: bool = True) -> SynthSample:
    """Render a scene: ideal depth, sensor artefacts, shaded colour, ground truth."""
    cam = spec.camera
    intr = cam.intrinsics
    world2cam = np.linalg.inv(cam.cam2world)
    shapes_w, models = _world_shapes(spec)
    shapes_c = [_to_camera(s, world2cam) for s, _, _ in shapes_w]
    names = tuple(n for _, n, _ in shapes_w)
    colors = np.array([c for _, _, c in shapes_w] + [(0.0, 0.0, 0.0)], dtype=np.float64)
    hit = raycast(shapes_c, intr, max_depth_m=20.0)
    rng = np.random.default_rng(spec.noise_seed)
    art = spec.artefacts if noise else replace(spec.artefacts, noise_scale=0.0)
    # shading: a light above and beside the camera, ambient term, mild sensor noise
    light = _unit(np.array([-0.3, -0.8, -0.5]))
    cos_view, lambert = hit.surface_terms(light)
    depth = apply_depth_noise(hit.depth, cos_view, rng, art, focal_px=intr.fx)
    idx = hit.shape_index
    shade = 0.45 + 0.55 * lambert
    shade += rng.integers(-4, 5, shade.shape, dtype=np.int8) * np.float32(1 / 200)
    # per channel: a 1-D lookup of the albedo (index -1 is the background) times the shade
    color = np.empty(idx.shape + (3,), np.uint8)
    lut_idx = idx + 1
    for k in range(3):
        lut = np.concatenate([[20.0 / 0.45], colors[:-1, k] * 255.0]).astype(np.float32)
        color[..., k] = np.clip(lut[lut_idx] * shade, 0, 255)
    frame = RGBDFrame(color, depth, cam, timestamp=spec.timestamp)
    # ground truth: which person / which pointing hand each pixel shows (lookup tables)
    owner_lut = np.full(len(names) + 1, -1, np.int32)
    hand_lut = np.full(len(names) + 1, -1, np.int32)
    hand_keys: list[tuple[int, str]] = []
    for model in models:
        for arm in model.forms:
            hand_keys.append((model.person, arm))
    for i, n in enumerate(names):
        if n.startswith("p"):
            pid_s, _, part = n[1:].partition("/")
            owner_lut[i] = int(pid_s)
            for k, (hp, ha) in enumerate(hand_keys):
                if hp == int(pid_s) and part.startswith(f"{ha}_hand"):
                    hand_lut[i] = k
    owner = owner_lut[idx]
    hand_of = hand_lut[idx]
    hands: list[HandTruth] = []
    people: list[PersonTruth] = []
    for model in models:
        pid = model.person
        pmask = owner == pid
        kp_cam = {k: transform_points(v, world2cam) for k, v in model.keypoints.items()}
        kp_px = {k: project_points(v[None], intr)[0] for k, v in kp_cam.items()}
        vis: dict[str, bool] = {}
        for kp_name, v in kp_cam.items():
            u, vv = kp_px[kp_name]
            ok = v[2] > 0 and 0 <= u < intr.width and 0 <= vv < intr.height
            if ok:
                iu, iv = int(u), int(vv)
                ok = bool(pmask[iv, iu]) and abs(float(hit.depth[iv, iu]) - v[2]) < 0.08
            vis[kp_name] = bool(ok)
        people.append(PersonTruth(
            pid, _bbox(pmask), transform_points(model.center, world2cam), model.center,
            dict(model.keypoints), kp_cam, kp_px, vis, tuple(sorted(model.forms)),
        ))
        for arm, form in model.forms.items():
            mcp_w, tip_w, d_world = model.arms[arm].pointing()
            hmask = hand_of == hand_keys.index((pid, arm))
            d_cam = transform_directions(d_world, world2cam)
            mcp_c = transform_points(mcp_w, world2cam)
            tip_c = transform_points(tip_w, world2cam)
            center = (mcp_c + tip_c) / 2
            n_vis = int(hmask.sum())
            if n_vis:
                vs, us = np.nonzero(hmask)
                zs = hit.depth[vs, us].astype(np.float64)
                pts = backproject(np.stack([us, vs], axis=1), zs, intr)
                hand_point = pts[int(np.argmin(np.linalg.norm(pts - center, axis=1)))]
                hand_center = pts.mean(axis=0)
            else:
                hand_point = center
                hand_center = center
            dist = float(np.linalg.norm(hand_center))
            los = float(np.degrees(np.arccos(min(1.0, abs(float(d_cam @ _unit(hand_center)))))))
            hands.append(HandTruth(pid, arm, form, d_cam, d_world, hand_point, tip_c, mcp_c,
                                   _bbox(hmask, 0.1) if n_vis else None, n_vis, dist,
                                   distance_band(dist), los, hand_factors(spec, pid, arm, los)))
    labels = np.where(idx >= 0, idx, -1).astype(np.int32)
    return SynthSample(frame, SynthTruth(tuple(hands), tuple(people)), hit.depth, labels, names, spec)


def render_pointing_scene(seed: int | list[int] = 0, *, min_visible_px: int = 40, noise: bool = True,
                          **kwargs: Any) -> SynthSample:
    """Sample and render one scene from a seed, redrawing until every pointing hand shows.

    Args:
        seed: the seed (an int or a list of ints, as numpy's ``default_rng`` takes); the same
            seed gives the same frame.
        min_visible_px: fewest visible pixels of each pointing hand (the seed's data set only
            holds frames where the pointing hand can be seen); 0 accepts any draw.
        noise: apply sensor artefacts.
        **kwargs: passed to :func:`sample_scene` (``band``, ``form``, ``n_people``, ...).
    """
    rng = np.random.default_rng(seed)
    for _ in range(100):
        sample = render(sample_scene(rng, **kwargs), noise=noise)
        if all(h.visible_pixels >= min_visible_px and h.hand_box is not None
               for h in sample.truth.hands):
            return sample
    raise RuntimeError(f"no draw with every pointing hand visible (>= {min_visible_px} px) in 100 tries")
