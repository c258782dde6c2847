"""Seeded draws of synthetic scenes: the scene's spec (camera, people, clutter) and its sampler.

:func:`sample_scene` draws a scene with the seed's variations (hand distance 0.5-4.5 m, arm
extended or bent, finger not parallel to the forearm, hand above and below the camera,
directions over the person's frontal hemisphere, simple to cluttered backgrounds) as a
:class:`SceneSpec`; :func:`deixis.synth.scene.render` turns it into a frame and its truth.

Example:
    >>> spec = sample_scene(np.random.default_rng(1))
    >>> len(spec.people), spec.camera.intrinsics.width
    (1, 640)
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from deixis.camera import Camera, Intrinsics, project_points, transform_points
from deixis.synth.body import HAND_FORMS, PointingArm, build_person
from deixis.synth.sensor import SensorArtefacts, sensor_artefacts
from deixis.synth.variation import (
    Variation,
    get_family,
    occluder_item,
    sample_wide_arm,
    toward_camera,
)

__all__ = [
    "BANDS",
    "DEFAULT_INTRINSICS",
    "PersonSpec",
    "SceneSpec",
    "camera_pose",
    "distance_band",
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
            pos = _solve_position(probe.arms[main_arm].pointing()[0], dir_xy, cam_pos, target)
            if pos is not None and var is not None and rng.random() < var.near_los_p:
                # point near the camera: aim the finger a few degrees off the line of sight,
                # re-pose and re-place (the hand moves a little with the arm)
                for _ in range(3):
                    d = toward_camera(rng, probe.arms[main_arm].pointing()[0] + np.r_[pos, 0.0], cam_pos,
                                      var.near_los_deg)
                    arms[main_arm] = replace(arms[main_arm], direction=d)
                    probe = build_person(pid, np.zeros(2), facing_yaw, arms, scale=scale,
                                         rng=np.random.default_rng(pid))
                    pos = _solve_position(probe.arms[main_arm].pointing()[0], dir_xy, cam_pos, target)
                    if pos is None:
                        break
            if pos is None:
                continue
            if any(np.linalg.norm(pos - p.position) < 0.8 for p in people):
                continue
            spec = PersonSpec(pid, pos, facing_yaw, arms, scale,
                              _rgb(rng, 0.1, 0.8))
            # the pointing hand must be in view and in front
            mcp_cam = transform_points(probe.arms[main_arm].pointing()[0] + np.r_[pos, 0.0], world2cam)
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
    items: list[tuple[str, np.ndarray, np.ndarray, np.ndarray, tuple[float, float, float]]] = []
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
        items.append((kind, center, rot, size / 2, _rgb(rng, 0.1, 0.9)))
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
        wall_color=_rgb(rng, 0.55, 0.9),
        artefacts=artefacts or SensorArtefacts(),
        noise_seed=int(rng.integers(0, 2**31 - 1)),
        side_wall_y_m=float(rng.uniform(2.0, 4.0)) if rng.random() < 0.5 else None,
        sensor="kinect_v1" if var is None else var.sensor,
        family="seed" if var is None else var.name,
        occluder=occluder,
    )


def _rgb(rng: np.random.Generator, low: float, high: float) -> tuple[float, float, float]:
    """An RGB albedo, each channel uniform in [low, high) (three draws of ``rng``)."""
    r, g, b = (float(c) for c in rng.uniform(low, high, 3))
    return (r, g, b)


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
    result: np.ndarray = dir_xy * fdist
    return result
