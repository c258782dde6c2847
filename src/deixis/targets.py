"""Scenes, ray-plane intersection and target choice (the second system's section 3.2, generalised).

A scene (world frame, REP 103: z up, metres) has planes and targets::

    planes:
      - {name: ceiling, point: [0, 0, 2.7], normal: [0, 0, -1]}
      - {name: wall, point: [4.0, 0, 0], normal: [-1, 0, 0]}
    targets:
      - {id: C1, plane: ceiling, center: [2.0, -1.4, 2.7], size: [0.7, 0.7]}
      - {id: cup, center: [1.5, 0.3, 0.0]}     # a point target with no plane

A ray ``o + t d`` meets a plane where ``t = n . (p0 - o) / (n . d)``; a ray parallel to it
(``|n . d|`` below 1e-9) or meeting it behind the origin (``t <= 0``) gives an explicit miss with
its reason. The first plane hit wins (the thesis' eq. 9-14 are the ceiling and wall cases). The
target is the one whose centre is nearest the hit point (eq. 15), among the targets on that plane
and the point targets; beyond the thesis, every target gets a probability from the ray's angular
uncertainty (a von Mises-Fisher cone around the ray: ``p ~ exp(kappa (cos a - 1))`` with
``kappa = 1 / sigma^2``, ``a`` the angle from the ray to the nearest point of the target), and
``"none"`` wins when no target lies within ``none_sigmas`` sigmas.

Panels are rectangles on their plane: ``size = [width, height]`` along the plane's in-plane axes
``u`` (horizontal: ``z x n``, or world x for horizontal planes) and ``v`` (``n x u``).

Example:
    >>> scene = scene_from_dict({"planes": [{"name": "wall", "point": [4, 0, 0], "normal": [-1, 0, 0]}],
    ...                          "targets": [{"id": "W1", "plane": "wall", "center": [4, 0, 1.5], "size": [0.7, 0.7]}]})
    >>> res = resolve_ray(scene, np.array([0.0, 0, 1.5]), np.array([1.0, 0, 0]), sigma_rad=0.05)
    >>> res.target, [round(x, 2) for x in res.hit]
    ('W1', [4.0, 0.0, 1.5])
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from deixis.errors import InputError, shown
from deixis.validation import unit, vec3

__all__ = [
    "Plane",
    "PlaneHit",
    "Resolution",
    "Scene",
    "Target",
    "intersect_plane",
    "resolve_ray",
    "scene_from_dict",
    "target_probabilities",
]


@dataclass(frozen=True, eq=False)
class Plane:
    """An infinite plane: a point on it and its unit normal (world frame)."""

    name: str
    point: np.ndarray
    normal: np.ndarray

    @property
    def axes(self) -> tuple[np.ndarray, np.ndarray]:
        """In-plane unit axes (u horizontal, v = n x u)."""
        n = self.normal
        up = np.array([0.0, 0.0, 1.0])
        u = np.cross(up, n)
        if np.linalg.norm(u) < 1e-6:  # horizontal plane: u along world x
            u = np.array([1.0, 0.0, 0.0]) - n * n[0]
        u = unit(u)
        return u, unit(np.cross(n, u))

    def to_plane_coords(self, p: np.ndarray) -> np.ndarray:
        """(..., 2) coordinates of world points in the plane's (u, v) axes, origin ``point``."""
        u, v = self.axes
        q = np.asarray(p, float) - self.point
        return np.stack([q @ u, q @ v], axis=-1)


@dataclass(frozen=True, eq=False)
class Target:
    """A panel on a plane (``plane`` and ``size`` set) or a point target in space."""

    id: str
    center: np.ndarray
    plane: str | None = None
    size: tuple[float, float] | None = None


@dataclass(frozen=True, eq=False)
class Scene:
    planes: tuple[Plane, ...]
    targets: tuple[Target, ...]
    source: str = "<scene>"

    def plane(self, name: str) -> Plane:
        for p in self.planes:
            if p.name == name:
                return p
        raise InputError(f"{self.source}: no plane named {name!r}")

    def target(self, tid: str) -> Target:
        for t in self.targets:
            if t.id == tid:
                return t
        raise InputError(f"{self.source}: no target with id {tid!r}")


# --------------------------------------------------------------------------------------------
# loading with errors that point at the line


def scene_from_dict(data: Any, source: str = "<scene>", lines: dict[tuple[str, int], int] | None = None,
                    on_plane_tolerance_m: float = 0.02) -> Scene:
    """Validate and build a :class:`Scene` (``lines`` maps (section, index) to a file line)."""

    def where(section: str, i: int) -> str:
        ln = (lines or {}).get((section, i))
        return f"{source}{f' line {ln}' if ln else ''} ({section}[{i}])"

    if not isinstance(data, dict):
        raise InputError(f"{source}: a scene must be a mapping with 'planes' and 'targets'")
    unknown = sorted(set(data) - {"planes", "targets", "name", "frame"})
    if unknown:
        raise InputError(f"{source}: unknown key(s) {unknown}; expected planes, targets")
    planes: list[Plane] = []
    plane_names: dict[str, int] = {}
    target_ids: set[str] = set()
    for section in ("planes", "targets"):
        if data.get(section) is not None and not isinstance(data[section], list):
            raise InputError(f"{source}: {section!r} must be a list, got {type(data[section]).__name__}")
    for i, p in enumerate(data.get("planes") or []):
        w = where("planes", i)
        if not isinstance(p, dict):
            raise InputError(f"{w}: a plane must be a mapping {{name, point, normal}}")
        extra = sorted(set(p) - {"name", "point", "normal"})
        if extra:
            raise InputError(f"{w}: unknown key(s) {extra}; expected name, point, normal")
        for k in ("name", "point", "normal"):
            if k not in p:
                raise InputError(f"{w}: missing key {k!r}")
        if not isinstance(p["name"], str) or not p["name"]:
            raise InputError(f"{w}: name must be a non-empty string, got {shown(p['name'])}")
        n = vec3(p["normal"], w, "normal", bound_m=None, unit_name="numbers")
        if np.max(np.abs(n)) < 1e-9:
            raise InputError(f"{w}: normal must not be zero")
        if p["name"] in plane_names:
            raise InputError(f"{w}: duplicate plane name {shown(p['name'])}")
        plane_names[p["name"]] = len(planes)
        planes.append(Plane(p["name"], vec3(p["point"], w, "point"), unit(n)))
    targets: list[Target] = []
    for i, t in enumerate(data.get("targets") or []):
        w = where("targets", i)
        if not isinstance(t, dict):
            raise InputError(f"{w}: a target must be a mapping {{id, center[, plane, size]}}")
        extra = sorted(set(t) - {"id", "center", "plane", "size"})
        if extra:
            raise InputError(f"{w}: unknown key(s) {extra}; expected id, center, plane, size")
        if "id" not in t or "center" not in t:
            raise InputError(f"{w}: a target needs 'id' and 'center'")
        if not isinstance(t["id"], str | int) or isinstance(t["id"], bool):
            raise InputError(f"{w}: id must be a string or a whole number, got {shown(t['id'])}")
        tid = str(t["id"])
        if tid in target_ids:
            raise InputError(f"{w}: duplicate target id {shown(tid)}")
        target_ids.add(tid)
        c = vec3(t["center"], w, "center")
        plane = t.get("plane")
        size = None
        if plane is not None:
            match = [planes[plane_names[plane]]] if isinstance(plane, str) and plane in plane_names else []
            if not match:
                raise InputError(f"{w}: plane {shown(plane)} is not defined; planes are "
                                 f"{shown(list(plane_names))}")
            off = abs(float((c - match[0].point) @ match[0].normal))
            if off > on_plane_tolerance_m:
                raise InputError(f"{w}: center {c.tolist()} is {off:.3f} m off its plane {plane!r}")
            if "size" in t:
                s = t["size"]
                if (not isinstance(s, list | tuple) or len(s) != 2
                        or not all(isinstance(x, int | float) and x > 0 and math.isfinite(x) for x in s)):
                    raise InputError(f"{w}: size must be [width, height] > 0 in metres, got {shown(s)}")
                size = (float(s[0]), float(s[1]))
        elif "size" in t:
            raise InputError(f"{w}: a target with a size needs its plane")
        targets.append(Target(tid, c, plane, size))
    if not planes and not targets:
        raise InputError(f"{source}: the scene has no planes and no targets")
    return Scene(tuple(planes), tuple(targets), source)


# --------------------------------------------------------------------------------------------
# geometry


@dataclass(frozen=True, eq=False)
class PlaneHit:
    """Where a ray meets one plane, or why it does not (``point`` None, ``reason`` set)."""

    plane: str
    t: float | None
    point: np.ndarray | None
    reason: str = ""


def intersect_plane(origin: np.ndarray, direction: np.ndarray, plane: Plane) -> PlaneHit:
    """Ray-plane intersection with explicit misses (parallel, behind)."""
    o = np.asarray(origin, float)
    d = unit(np.asarray(direction, float))
    denom = float(plane.normal @ d)
    if abs(denom) < 1e-9:
        return PlaneHit(plane.name, None, None, "ray parallel to the plane")
    t = float(plane.normal @ (plane.point - o)) / denom
    if t <= 0:
        return PlaneHit(plane.name, t, None, "plane is behind the ray's origin")
    return PlaneHit(plane.name, t, o + t * d)


def _nearest_point(target: Target, scene: Scene, p: np.ndarray) -> np.ndarray:
    """The point of a target nearest ``p``: the panel rectangle's nearest point, or the centre."""
    if target.plane is None or target.size is None:
        return target.center
    pl = scene.plane(target.plane)
    u, v = pl.axes
    q = p - target.center
    a = float(np.clip(q @ u, -target.size[0] / 2, target.size[0] / 2))
    b = float(np.clip(q @ v, -target.size[1] / 2, target.size[1] / 2))
    return target.center + a * u + b * v


def target_probabilities(scene: Scene, origin: np.ndarray, direction: np.ndarray, sigma_rad: float,
                         hit: np.ndarray | None = None, none_sigmas: float = 3.0) -> dict[str, float]:
    """Probability of each target (and ``"none"``) from the ray's angular uncertainty."""
    o = np.asarray(origin, float)
    d = unit(np.asarray(direction, float))
    sigma = max(float(sigma_rad), 1e-4)
    kappa = 1.0 / (sigma * sigma)
    logits: dict[str, float] = {}
    for t in scene.targets:
        ref = hit if hit is not None else o + d * float(np.linalg.norm(t.center - o))
        q = _nearest_point(t, scene, ref) - o
        nq = float(np.linalg.norm(q))
        cos_a = float(q @ d) / nq if nq > 1e-9 else 1.0
        logits[t.id] = kappa * (cos_a - 1.0)
    logits["none"] = kappa * (math.cos(min(none_sigmas * sigma, math.pi)) - 1.0)
    m = max(logits.values())
    w = {k: math.exp(v - m) for k, v in logits.items()}
    s = sum(w.values())
    return {k: v / s for k, v in w.items()}


@dataclass(frozen=True, eq=False)
class Resolution:
    """What a pointing ray refers to.

    Attributes:
        hit: (3,) world point where the ray meets the first plane, or None.
        plane: that plane's name, or None.
        target: the nearest target's id (eq. 15), or None when nothing is hit.
        probabilities: target id (and ``"none"``) -> probability.
        reasons: per plane, why it was not hit.
        distance_m: from the hit to the chosen target's centre.
    """

    hit: np.ndarray | None
    plane: str | None
    target: str | None
    probabilities: dict[str, float] = field(default_factory=dict)
    reasons: dict[str, str] = field(default_factory=dict)
    distance_m: float | None = None

    @property
    def most_probable(self) -> str:
        return max(self.probabilities, key=lambda k: self.probabilities[k]) if self.probabilities else "none"


def resolve_ray(scene: Scene, origin: np.ndarray, direction: np.ndarray, sigma_rad: float = 0.1,
                none_sigmas: float = 3.0, planes: list[str] | None = None) -> Resolution:
    """The first plane hit, the nearest target (eq. 15) and the target probabilities.

    Args:
        planes: only these planes (the thesis intersects each task with its own plane:
            eq. 9-11 for ceiling tasks, 12-14 for wall tasks); default all.
    """
    use = scene.planes if planes is None else tuple(scene.plane(n) for n in planes)
    hits = [intersect_plane(origin, direction, p) for p in use]
    reasons = {h.plane: h.reason for h in hits if h.point is None}
    valid = [h for h in hits if h.point is not None]
    o = np.asarray(origin, float)
    d = unit(np.asarray(direction, float))
    if not valid:
        # point targets can still be referred to without a plane
        point_targets = [t for t in scene.targets if t.plane is None]
        probs = target_probabilities(scene, o, d, sigma_rad, None, none_sigmas)
        if point_targets:
            dist = [float(np.linalg.norm(np.cross(t.center - o, d))) for t in point_targets]
            best = point_targets[int(np.argmin(dist))]
            return Resolution(None, None, best.id, probs, reasons, min(dist))
        return Resolution(None, None, None, probs, reasons)
    first = min(valid, key=lambda h: h.t)  # type: ignore[arg-type, return-value]
    cands = [t for t in scene.targets if t.plane == first.plane or (t.plane is None and planes is None)]
    probs = target_probabilities(scene, o, d, sigma_rad, first.point, none_sigmas)
    if not cands:
        return Resolution(first.point, first.plane, None, probs, reasons)
    # panels on the hit plane: distance from the hit (eq. 15); point targets: distance from the
    # ray (a cup on the floor is not "near" a hit on the wall just because the wall is close)
    dist = []
    for t in cands:
        if t.plane is None:
            q = t.center - o
            dist.append(float(np.linalg.norm(np.cross(q, d))) if float(q @ d) > 0 else float("inf"))
        else:
            dist.append(float(np.linalg.norm(first.point - t.center)))
    k = int(np.argmin(dist))
    if not np.isfinite(dist[k]):
        return Resolution(first.point, first.plane, None, probs, reasons)
    return Resolution(first.point, first.plane, cands[k].id, probs, reasons, dist[k])
