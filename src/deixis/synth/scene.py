"""Seeded synthetic RGB-D scenes of people pointing, with exact ground truth.

A scene has a depth camera on a robot (0.74 m high by default, as in the seed's data set),
people standing on a floor in front of a wall, clutter objects, and for each pointing hand the
exact finger direction. :func:`sample_scene` draws a scene with the seed's variations (hand
distance 0.5-4.5 m, arm extended or bent, finger not parallel to the forearm, hand above and
below the camera, directions over the person's frontal hemisphere, simple to cluttered
backgrounds); :func:`render` casts rays, adds sensor artefacts and shades a colour image.

Example:
    >>> s = render_pointing_scene(seed=1)
    >>> s.frame.depth.shape, s.truth.hands[0].form in ("one_finger", "flat")
    ((480, 640), True)
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from deixis.camera import Camera, Intrinsics, project_points, transform_directions, transform_points
from deixis.frame import Box, RGBDFrame
from deixis.synth.body import (
    HAND_FORMS,
    PersonModel,
    PointingArm,
    build_person,
    rotate,
)
from deixis.synth.primitives import Box3, Ellipsoid, Plane3, Shape, Sphere, raycast
from deixis.synth.sensor import SensorArtefacts, apply_depth_noise, sensor_artefacts
from deixis.synth.truth import HandTruth, PersonTruth, SynthSample, SynthTruth
from deixis.synth.variation import (
    Variation,
    get_family,
    hand_factors,
    occluder_item,
    sample_wide_arm,
    toward_camera,
)

__all__ = [
    "BANDS",
    "HandTruth",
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

#: Distance bands of the seed's Table II (hand distance from the camera, metres).
BANDS: dict[str, tuple[float, float]] = {"close": (0.5, 1.5), "far": (1.5, 2.5), "distant": (2.5, 4.5)}


def distance_band(distance_m: float) -> str:
    """The seed's band name for a hand distance (``close``, ``far``, ``distant`` or ``out``)."""
    for name, (lo, hi) in BANDS.items():
        if lo <= distance_m < hi or (name == "distant" and distance_m == hi):
            return name
    return "out"


def camera_pose(height_m: float = 0.74, pitch_deg: float = 0.0, x_m: float = 0.0,
                y_m: float = 0.0, yaw_deg: float = 0.0) -> np.ndarray:
    """``cam2world`` of a camera at (x, y, height) looking along world +x (then yawed, pitched).

    Positive pitch looks up.
    """
    base = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])
    yaw, pitch = np.radians(yaw_deg), np.radians(pitch_deg)
    ry = np.array([[np.cos(yaw), -np.sin(yaw), 0], [np.sin(yaw), np.cos(yaw), 0], [0, 0, 1]])
    # pitch about the world y axis after yaw; looking up means rotating the forward axis up
    rp = np.array([[np.cos(pitch), 0, -np.sin(pitch)], [0, 1, 0], [np.sin(pitch), 0, np.cos(pitch)]])
    m = np.eye(4)
    m[:3, :3] = ry @ rp @ base
    m[:3, 3] = [x_m, y_m, height_m]
    return m


@dataclass(frozen=True, eq=False)
class PersonSpec:
    """One person of a scene (world frame)."""

    person: int
    position: np.ndarray
    yaw_rad: float
    arms: dict[str, PointingArm]
    scale: float = 1.0
    shirt: tuple[float, float, float] = (0.25, 0.35, 0.6)


@dataclass(frozen=True, eq=False)
class SceneSpec:
    """Everything needed to render one frame deterministically."""

    camera: Camera
    people: tuple[PersonSpec, ...]
    wall_x_m: float = 6.0
    clutter: tuple[tuple[str, np.ndarray, np.ndarray, np.ndarray, tuple[float, float, float]], ...] = ()
    wall_color: tuple[float, float, float] = (0.8, 0.78, 0.7)
    floor_color: tuple[float, float, float] = (0.45, 0.42, 0.4)
    artefacts: SensorArtefacts = field(default_factory=SensorArtefacts)
    noise_seed: int = 0
    timestamp: float = 0.0
    side_wall_y_m: float | None = None
    sensor: str = "kinect_v1"
    family: str = "seed"
    occluder: str = "none"


DEFAULT_INTRINSICS = Intrinsics(525.0, 525.0, 319.5, 239.5, 640, 480)


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


def _sample_direction(rng: np.random.Generator, facing: np.ndarray, arm: str,
                      elevation_range_deg: tuple[float, float] = (-40.0, 50.0)) -> np.ndarray:
    """A pointing direction over the person's frontal hemisphere, on the arm's own side."""
    sgn = -1.0 if arm == "right" else 1.0  # right arm points to the person's right
    az = np.radians(sgn * rng.uniform(-25.0, 85.0))
    el = np.radians(rng.uniform(*elevation_range_deg))
    yaw = np.arctan2(facing[1], facing[0]) + az
    return np.array([np.cos(el) * np.cos(yaw), np.cos(el) * np.sin(yaw), np.sin(el)])


def _sample_arm(rng: np.random.Generator, direction: np.ndarray, form: str | None) -> PointingArm:
    form = form or str(rng.choice(HAND_FORMS, p=[0.65, 0.35]))
    bent = rng.random() < 0.35
    return PointingArm(
        direction=direction,
        form=form,
        elbow_flex_deg=float(rng.uniform(30, 75)) if bent else float(rng.uniform(0, 10)),
        hand_dev_deg=float(rng.uniform(0, 15) if form == "one_finger" else rng.uniform(0, 6)),
        wrist_dev_deg=float(rng.uniform(0, 15)),
        dev_azimuth_rad=float(rng.uniform(0, 2 * np.pi)),
        finger_bend_deg=float(rng.uniform(0, 12) if rng.random() < 0.7 else rng.uniform(12, 30)),
        roll_deg=float(rng.uniform(-100, 20)),
        reach=float(rng.uniform(0.95, 1.0)),
    )


def sample_scene(
    rng: np.random.Generator,
    *,
    hand_distance_m: float | None = None,
    band: str | None = None,
    form: str | None = None,
    n_people: int = 1,
    both_hands: bool = False,
    clutter: int | None = None,
    camera_height_m: float = 0.74,
    intrinsics: Intrinsics = DEFAULT_INTRINSICS,
    artefacts: SensorArtefacts | None = None,
    max_tries: int = 400,
    variation: Variation | str | None = None,
) -> SceneSpec:
    """Draw a scene with the seed's variations.

    Args:
        rng: the random generator.
        hand_distance_m: the pointing hand's distance from the camera; drawn from ``band``
            (default: uniformly in 0.5-4.5 m) when None.
        band: ``close``, ``far`` or ``distant``.
        form: ``one_finger`` or ``flat``; random when None (65% one finger).
        n_people: people in the scene; all of them point.
        both_hands: each person points with both hands.
        clutter: clutter objects; random 0-8 when None.
        variation: the wide randomisation (a :class:`deixis.synth.variation.Variation`, a
            family name or ``"wide"``); None draws the seed's variations only (the same
            frames as before the wide randomisation existed).
    """
    var = None if variation is None else get_family(variation)
    if band is not None and band not in BANDS:
        raise ValueError(f"band must be one of {sorted(BANDS)}, got {band!r}")
    lo, hi = BANDS[band] if band else (0.5, 4.5)
    # a little inside the band: the measured hand centre differs from the knuckle a few cm
    target = (float(hand_distance_m) if hand_distance_m is not None
              else float(rng.uniform(lo + 0.04, hi - 0.04)))
    # a robot looks up at a person who stands close (the seed's close-range frames)
    pitch = float(rng.uniform(-3, 8)) + float(np.clip((2.0 - target) * 18.0, 0.0, 27.0))
    cam2world = camera_pose(camera_height_m, pitch_deg=pitch)
    camera = Camera(intrinsics, depth_scale=0.001, depth_encoding="z", cam2world=cam2world)
    world2cam = np.linalg.inv(cam2world)
    people: list[PersonSpec] = []
    half_fov = np.arctan((intrinsics.width / 2) / intrinsics.fx)
    for pid in range(n_people):
        for _ in range(max_tries):
            facing_yaw = np.pi + rng.uniform(-np.radians(60), np.radians(60))
            facing = np.array([np.cos(facing_yaw), np.sin(facing_yaw), 0.0])
            arms_used = ("left", "right") if both_hands else (str(rng.choice(["left", "right"])),)
            if var is None:
                arms = {a: _sample_arm(rng, _sample_direction(rng, facing, a), form) for a in arms_used}
                scale = float(rng.uniform(0.92, 1.06))
            else:
                arms = {a: sample_wide_arm(rng, _sample_direction(rng, facing, a), form, var, a)
                        for a in arms_used}
                scale = float(rng.uniform(*var.person_scale))
            # the hand's offset from the body origin, then solve the body distance
            probe = build_person(pid, np.zeros(2), facing_yaw, arms, scale=scale, rng=rng)
            main_arm = arms_used[0]
            lateral = rng.uniform(-0.6, 0.6) * half_fov
            if n_people > 1:
                lateral = (pid - (n_people - 1) / 2) * 1.4 * half_fov / max(n_people, 2) + rng.uniform(-0.05, 0.05)
            dir_xy = np.array([np.cos(lateral), np.sin(lateral)])
            cam_pos = cam2world[:3, 3]
            pos = _solve_position(probe.arms[main_arm].mcp, dir_xy, cam_pos, target)
            if pos is not None and var is not None and rng.random() < var.near_los_p:
                # point near the camera: aim the finger a few degrees off the line of sight,
                # re-pose and re-place (the hand moves a little with the arm)
                for _ in range(3):
                    d = toward_camera(rng, probe.arms[main_arm].mcp + np.r_[pos, 0.0], cam_pos,
                                      var.near_los_deg)
                    arms[main_arm] = replace(arms[main_arm], direction=d)
                    probe = build_person(pid, np.zeros(2), facing_yaw, arms, scale=scale,
                                         rng=np.random.default_rng(pid))
                    pos = _solve_position(probe.arms[main_arm].mcp, dir_xy, cam_pos, target)
                    if pos is None:
                        break
            if pos is None:
                continue
            if any(np.linalg.norm(pos - p.position) < 0.8 for p in people):
                continue
            spec = PersonSpec(pid, pos, facing_yaw, arms, scale,
                              tuple(float(x) for x in rng.uniform(0.1, 0.8, 3)))
            # the pointing hand must be in view and in front
            mcp_cam = transform_points(probe.arms[main_arm].mcp + np.r_[pos, 0.0], world2cam)
            uv = project_points(mcp_cam[None], intrinsics)[0]
            if mcp_cam[2] <= 0.3 or not (15 < uv[0] < intrinsics.width - 15 and 15 < uv[1] < intrinsics.height - 15):
                continue
            people.append(spec)
            break
        else:
            raise RuntimeError("could not place a person in view; widen the distance range")
    far = max(float(np.linalg.norm(p.position)) for p in people)
    wall_x = far + float(rng.uniform(0.8, 3.0))
    n_clutter = int(rng.integers(0, 9)) if clutter is None else int(clutter)
    items = []
    kinds = ["box", "ellipsoid", "sphere"] if var is None else list(var.clutter_kinds)
    for _ in range(n_clutter):
        kind = str(rng.choice(kinds))
        x = float(rng.uniform(0.8, wall_x - 0.2))
        y = float(rng.uniform(-1.0, 1.0) * np.tan(half_fov) * x)
        if any(np.linalg.norm(np.array([x, y]) - p.position) < 0.7 for p in people):
            continue
        size = rng.uniform([0.1, 0.1, 0.1], [0.6, 0.6, 1.2])
        center = np.array([x, y, size[2] / 2 if kind != "sphere" else size[0] / 2])
        yaw = rng.uniform(0, np.pi)
        rot = np.array([[np.cos(yaw), -np.sin(yaw), 0], [np.sin(yaw), np.cos(yaw), 0], [0, 0, 1.0]])
        items.append((kind, center, rot, size / 2, tuple(float(c) for c in rng.uniform(0.1, 0.9, 3))))
    occluder = "none"
    if var is not None:
        if rng.random() < var.occlusion_p:
            p0 = people[0]
            arm0 = next(iter(p0.arms))
            model0 = build_person(p0.person, p0.position, p0.yaw_rad, p0.arms, scale=p0.scale,
                                  rng=np.random.default_rng(p0.person + 7))
            pose = model0.arms[arm0]
            occluder = str(rng.choice(var.occluders))
            items.append(occluder_item(rng, pose.wrist, cam2world[:3, 3], occluder,
                                       p0.arms[arm0].hand_scale * p0.scale, pose.finger_direction))
        if artefacts is None:
            artefacts = sensor_artefacts(var.sensor)
    return SceneSpec(
        camera=camera,
        people=tuple(people),
        wall_x_m=wall_x,
        clutter=tuple(items),
        wall_color=tuple(float(c) for c in rng.uniform(0.55, 0.9, 3)),
        artefacts=artefacts or SensorArtefacts(),
        noise_seed=int(rng.integers(0, 2**31 - 1)),
        side_wall_y_m=float(rng.uniform(2.0, 4.0)) if rng.random() < 0.5 else None,
        sensor="kinect_v1" if var is None else var.sensor,
        family="seed" if var is None else var.name,
        occluder=occluder,
    )


def _solve_position(hand_off: np.ndarray, dir_xy: np.ndarray, cam_pos: np.ndarray,
                    target: float) -> np.ndarray | None:
    """Floor position along ``dir_xy`` that puts the hand ``target`` m from the camera."""
    # |f * dir_xy + hand_off_xy - cam_xy|^2 + dz^2 = target^2  (quadratic in f)
    off = hand_off[:2] - cam_pos[:2]
    dz = hand_off[2] - cam_pos[2]
    b = float(dir_xy @ off)
    c = float(off @ off + dz * dz - target * target)
    disc = b * b - c
    if disc < 0:
        return None
    fdist = -b + np.sqrt(disc)
    if fdist < 0.3:
        return None
    return dir_xy * fdist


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
                       tuple(c * 0.9 for c in spec.wall_color)))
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
    from deixis.synth.primitives import Capsule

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
        vis = {}
        for k, v in kp_cam.items():
            u, vv = kp_px[k]
            ok = v[2] > 0 and 0 <= u < intr.width and 0 <= vv < intr.height
            if ok:
                iu, iv = int(u), int(vv)
                ok = bool(pmask[iv, iu]) and abs(float(hit.depth[iv, iu]) - v[2]) < 0.08
            vis[k] = bool(ok)
        people.append(PersonTruth(
            pid, _bbox(pmask), transform_points(model.center, world2cam), model.center,
            dict(model.keypoints), kp_cam, kp_px, vis, tuple(sorted(model.forms)),
        ))
        for arm, form in model.forms.items():
            pose = model.arms[arm]
            hmask = hand_of == hand_keys.index((pid, arm))
            d_world = pose.finger_direction
            d_cam = transform_directions(d_world, world2cam)
            mcp_c = transform_points(pose.mcp, world2cam)
            tip_c = transform_points(pose.tip, world2cam)
            center = (mcp_c + tip_c) / 2
            n_vis = int(hmask.sum())
            if n_vis:
                vs, us = np.nonzero(hmask)
                zs = hit.depth[vs, us].astype(np.float64)
                pts = np.stack([(us - intr.cx) / intr.fx * zs, (vs - intr.cy) / intr.fy * zs, zs], 1)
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
                          **kwargs: object) -> SynthSample:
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
        sample = render(sample_scene(rng, **kwargs), noise=noise)  # type: ignore[arg-type]
        if all(h.visible_pixels >= min_visible_px and h.hand_box is not None
               for h in sample.truth.hands):
            return sample
    raise RuntimeError(f"no draw with every pointing hand visible (>= {min_visible_px} px) in 100 tries")


def perturb_direction(d: np.ndarray, angle_deg: float, rng: np.random.Generator) -> np.ndarray:
    """``d`` rotated by ``angle_deg`` about a random perpendicular axis (for tests)."""
    axis = np.cross(d, rng.normal(size=3))
    return rotate(d, axis, np.radians(angle_deg))
