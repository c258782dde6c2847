"""Vectorised ray casting of analytic shapes for the synthetic depth camera.

Every shape is given in the camera frame (OpenCV: x right, y down, z forward, metres). Rays leave
the camera centre through pixel centres. :func:`raycast` returns, per pixel, the z depth of the
first hit, the index of the shape hit (-1 for none) and the surface normal there. Each shape is
only tested against the pixels inside its projected bounding box, so small shapes (finger
phalanges) cost little.

Example:
    >>> from deixis.camera import Intrinsics
    >>> intr = Intrinsics(525, 525, 319.5, 239.5, 640, 480)
    >>> hit = raycast([Sphere(np.array([0, 0, 2.0]), 0.1)], intr)
    >>> round(float(hit.depth[240, 320]), 3)
    1.9
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from deixis.camera import Intrinsics

__all__ = ["Box3", "Capsule", "Ellipsoid", "Hit", "Plane3", "Shape", "Sphere", "raycast"]


class Shape:
    """A shape: ``intersect(rays (M, 3) unit) -> (t (M,), normals (M, 3))`` with inf for misses."""

    def bounding_sphere(self) -> tuple[np.ndarray, float] | None:
        """(centre, radius) or None for unbounded shapes (planes)."""
        raise NotImplementedError

    def intersect(self, rays: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        raise NotImplementedError


def _solve_quadratic_near(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Smallest positive root of ``a t^2 + 2 b t + c = 0`` (inf when none)."""
    disc = b * b - a * c
    ok = (disc >= 0) & (a > 1e-15)
    sq = np.sqrt(np.where(ok, disc, 0.0))
    a_safe = np.where(ok, a, 1.0)
    t1 = (-b - sq) / a_safe
    t2 = (-b + sq) / a_safe
    t = np.where(t1 > 1e-6, t1, np.where(t2 > 1e-6, t2, np.inf))
    return np.where(ok, t, np.inf)


@dataclass(frozen=True, eq=False)
class Sphere(Shape):
    center: np.ndarray
    radius: float

    def bounding_sphere(self) -> tuple[np.ndarray, float]:
        return np.asarray(self.center, float), float(self.radius)

    def intersect(self, rays: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        c = np.asarray(self.center, float)
        b = -(rays @ c)
        t = _solve_quadratic_near(np.ones(len(rays)), b, np.full(len(rays), c @ c - self.radius**2))
        p = rays * np.where(np.isfinite(t), t, 0.0)[:, None]
        n = (p - c) / self.radius
        return t, n


@dataclass(frozen=True, eq=False)
class Capsule(Shape):
    """A cylinder of radius ``radius`` from ``a`` to ``b`` with hemispherical caps."""

    a: np.ndarray
    b: np.ndarray
    radius: float

    def bounding_sphere(self) -> tuple[np.ndarray, float]:
        a, b = np.asarray(self.a, float), np.asarray(self.b, float)
        return (a + b) / 2, float(np.linalg.norm(b - a) / 2 + self.radius)

    def intersect(self, rays: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        a, b, r = np.asarray(self.a, float), np.asarray(self.b, float), float(self.radius)
        axis = b - a
        length = float(np.linalg.norm(axis))
        m = len(rays)
        if length < 1e-9:
            return Sphere(a, r).intersect(rays)
        w = axis / length
        # infinite cylinder around the axis through a, ray origin at 0: o = -a
        o = -a
        dw = rays @ w
        ow = float(o @ w)
        dperp = rays - np.outer(dw, w)
        operp = o - ow * w
        qa = np.einsum("ij,ij->i", dperp, dperp)
        qb = dperp @ operp
        qc = np.full(m, operp @ operp - r * r)
        t_cyl = _solve_quadratic_near(qa, qb, qc)
        s = ow + np.where(np.isfinite(t_cyl), t_cyl, 0.0) * dw
        t_cyl = np.where((s >= 0) & (s <= length), t_cyl, np.inf)
        t_a, n_a = Sphere(a, r).intersect(rays)
        t_b, n_b = Sphere(b, r).intersect(rays)
        t = np.minimum(np.minimum(t_cyl, t_a), t_b)
        p = rays * np.where(np.isfinite(t), t, 0.0)[:, None]
        s_hit = np.clip((p - a) @ w, 0.0, length)
        n = (p - (a + np.outer(s_hit, w))) / r
        return t, n


@dataclass(frozen=True, eq=False)
class Ellipsoid(Shape):
    """Centre, rotation (columns are the local axes in the camera frame) and semi-axes."""

    center: np.ndarray
    rotation: np.ndarray
    semi_axes: np.ndarray

    def bounding_sphere(self) -> tuple[np.ndarray, float]:
        return np.asarray(self.center, float), float(np.max(self.semi_axes))

    def intersect(self, rays: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        c = np.asarray(self.center, float)
        r = np.asarray(self.rotation, float)
        s = np.asarray(self.semi_axes, float)
        o = (r.T @ (-c)) / s
        d = (rays @ r) / s
        qa = np.einsum("ij,ij->i", d, d)
        qb = d @ o
        qc = np.full(len(rays), o @ o - 1.0)
        t = _solve_quadratic_near(qa, qb, qc)
        local = o + d * np.where(np.isfinite(t), t, 0.0)[:, None]
        n = (local / s) @ r.T
        n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-12)
        return t, n


@dataclass(frozen=True, eq=False)
class Box3(Shape):
    """An oriented box: centre, rotation (columns = local axes), half extents."""

    center: np.ndarray
    rotation: np.ndarray
    half_extents: np.ndarray

    def bounding_sphere(self) -> tuple[np.ndarray, float]:
        return np.asarray(self.center, float), float(np.linalg.norm(self.half_extents))

    def intersect(self, rays: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        c = np.asarray(self.center, float)
        r = np.asarray(self.rotation, float)
        e = np.asarray(self.half_extents, float)
        o = r.T @ (-c)
        d = rays @ r
        with np.errstate(divide="ignore", invalid="ignore"):
            inv = 1.0 / np.where(np.abs(d) < 1e-12, 1e-12, d)
            t1 = (-e - o) * inv
            t2 = (e - o) * inv
        tmin = np.minimum(t1, t2).max(axis=1)
        tmax = np.maximum(t1, t2).min(axis=1)
        hit = (tmax >= tmin) & (tmax > 1e-6)
        t = np.where(hit, np.where(tmin > 1e-6, tmin, tmax), np.inf)
        local = o + d * np.where(np.isfinite(t), t, 0.0)[:, None]
        k = np.argmax(np.abs(local) / e, axis=1)
        n_local = np.zeros_like(local)
        n_local[np.arange(len(local)), k] = np.sign(local[np.arange(len(local)), k])
        return t, n_local @ r.T


@dataclass(frozen=True, eq=False)
class Plane3(Shape):
    """An infinite plane through ``point`` with ``normal`` (facing the camera is not required)."""

    point: np.ndarray
    normal: np.ndarray

    def bounding_sphere(self) -> None:
        return None

    def intersect(self, rays: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        n = np.asarray(self.normal, float)
        n = n / np.linalg.norm(n)
        denom = rays @ n
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (np.asarray(self.point, float) @ n) / denom
        t = np.where((np.abs(denom) > 1e-9) & (t > 1e-6), t, np.inf)
        return t, np.broadcast_to(n, rays.shape).copy()


@dataclass(frozen=True, eq=False)
class Hit:
    """Per-pixel result of :func:`raycast`.

    Attributes:
        depth: (H, W) float32 z depth in metres, 0 where nothing was hit.
        shape_index: (H, W) int32 index of the shape hit, -1 for none.
        normals: (H, W, 3) float32 unit surface normals (camera frame), 0 where nothing.
        rays: (H, W, 3) float32 unit ray directions.
    """

    depth: np.ndarray
    shape_index: np.ndarray
    normals: np.ndarray
    rays: np.ndarray


_RAY_CACHE: dict[tuple[float, float, float, float, int, int], np.ndarray] = {}


def _unit_rays(intr: Intrinsics) -> np.ndarray:
    key = (intr.fx, intr.fy, intr.cx, intr.cy, intr.width, intr.height)
    rays = _RAY_CACHE.get(key)
    if rays is None:
        v, u = np.mgrid[0 : intr.height, 0 : intr.width]
        d = np.stack([(u - intr.cx) / intr.fx, (v - intr.cy) / intr.fy, np.ones(u.shape)], axis=-1)
        rays = d / np.linalg.norm(d, axis=-1, keepdims=True)
        if len(_RAY_CACHE) > 8:
            _RAY_CACHE.clear()
        _RAY_CACHE[key] = rays
    return rays


def _pixel_window(center: np.ndarray, radius: float, intr: Intrinsics) -> tuple[int, int, int, int] | None:
    """Conservative pixel window of a bounding sphere; None when it is entirely behind."""
    cz = float(center[2])
    if cz + radius <= 1e-3:
        return None
    if cz - radius <= 0.05:
        return (0, 0, intr.width, intr.height)
    zs = np.array([cz - radius, cz + radius])
    # x/z and y/z are monotonic in each variable, so the corners bound the projection
    xs = np.array([center[0] - radius, center[0] + radius])
    ys = np.array([center[1] - radius, center[1] + radius])
    us = intr.fx * (xs[:, None] / zs[None, :]) + intr.cx
    vs = intr.fy * (ys[:, None] / zs[None, :]) + intr.cy
    u0 = max(int(np.floor(us.min())) - 1, 0)
    u1 = min(int(np.ceil(us.max())) + 2, intr.width)
    v0 = max(int(np.floor(vs.min())) - 1, 0)
    v1 = min(int(np.ceil(vs.max())) + 2, intr.height)
    if u1 <= u0 or v1 <= v0:
        return None
    return (u0, v0, u1, v1)


def raycast(shapes: list[Shape], intr: Intrinsics, max_depth_m: float = 50.0) -> Hit:
    """Cast one ray per pixel and keep the nearest hit.

    Args:
        shapes: shapes in the camera frame.
        intr: the camera intrinsics.
        max_depth_m: hits beyond this z are ignored.
    """
    h, w = intr.height, intr.width
    rays = _unit_rays(intr)
    best_t = np.full((h, w), np.inf)
    index = np.full((h, w), -1, np.int32)
    normals = np.zeros((h, w, 3))
    for i, shape in enumerate(shapes):
        bs = shape.bounding_sphere()
        if bs is None:
            win = (0, 0, w, h)
        else:
            win = _pixel_window(bs[0], bs[1], intr)
            if win is None:
                continue
        u0, v0, u1, v1 = win
        sub = rays[v0:v1, u0:u1].reshape(-1, 3)
        t, n = shape.intersect(sub)
        t = t.reshape(v1 - v0, u1 - u0)
        closer = t < best_t[v0:v1, u0:u1]
        if not np.any(closer):
            continue
        best_t[v0:v1, u0:u1] = np.where(closer, t, best_t[v0:v1, u0:u1])
        index[v0:v1, u0:u1] = np.where(closer, i, index[v0:v1, u0:u1])
        nn = n.reshape(v1 - v0, u1 - u0, 3)
        normals[v0:v1, u0:u1] = np.where(closer[..., None], nn, normals[v0:v1, u0:u1])
    z = best_t * rays[..., 2]
    miss = ~np.isfinite(z) | (z > max_depth_m)
    z[miss] = 0.0
    index[miss] = -1
    normals[miss] = 0.0
    # normals face the camera
    flip = np.einsum("ijk,ijk->ij", normals, rays) > 0
    normals[flip] *= -1
    return Hit(z.astype(np.float32), index, normals.astype(np.float32), rays.astype(np.float32))
