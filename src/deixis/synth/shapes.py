"""Analytic shapes for the synthetic depth camera: ray intersections, normals, pixel windows.

Every shape is given in the camera frame (OpenCV: x right, y down, z forward, metres) and is
hit by unit rays leaving the camera centre: ``intersect(rays (M, 3)) -> t (M,)`` (inf for a
miss), ``normals(points (K, 3)) -> (K, 3)`` and ``pixel_window(intr)``, the pixels its
bounding sphere can cover (what :func:`deixis.synth.primitives.raycast` tests it against).

Example:
    >>> t = Sphere(np.array([0, 0, 2.0]), 0.1).intersect(np.array([[0, 0, 1.0]]))
    >>> round(float(t[0]), 3)
    1.9
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from deixis.camera import Intrinsics

__all__ = ["Box3", "Capsule", "Ellipsoid", "Plane3", "Shape", "Sphere"]


class Shape:
    """A shape: ``intersect(rays (M, 3) unit) -> t (M,)`` (inf for misses) and
    ``normals(points (K, 3)) -> (K, 3)`` unit outward normals at surface points."""

    def bounding_sphere(self) -> tuple[np.ndarray, float] | None:
        """(centre, radius) or None for unbounded shapes (planes)."""
        raise NotImplementedError

    def intersect(self, rays: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    def normals(self, points: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    def pixel_window(self, intr: Intrinsics) -> tuple[int, int, int, int] | None:
        """Pixels the shape can cover (x0, y0, x1, y1), None when it cannot be seen."""
        bs = self.bounding_sphere()
        if bs is None:
            return (0, 0, intr.width, intr.height)
        return _pixel_window(bs[0], bs[1], intr)


def _nearest_root(qa: np.ndarray | float, qb: np.ndarray, qc: float) -> np.ndarray:
    """Smallest positive ``t`` of ``qa t^2 + 2 qb t + qc = 0`` per ray (inf when none).

    Args:
        qa: (M,) or a scalar, > 0; qb: (M,); qc: the constant term shared by all rays.
    """
    disc = qb * qb - qa * qc
    t = np.full(len(qb), np.inf)
    ok = np.flatnonzero(disc >= 0)
    if ok.size:
        sq = np.sqrt(disc[ok])
        a = qa[ok] if isinstance(qa, np.ndarray) else qa
        t1 = (-qb[ok] - sq) / a
        t2 = (-qb[ok] + sq) / a
        t[ok] = np.where(t1 > 1e-6, t1, np.where(t2 > 1e-6, t2, np.inf))
    return t


def _sphere_t(rays: np.ndarray, c: np.ndarray, r: float) -> np.ndarray:
    """Nearest positive hit of unit rays from the origin with a sphere (inf when none)."""
    return _nearest_root(1.0, -(rays @ c), float(c @ c) - r * r)


@dataclass(frozen=True, eq=False)
class Sphere(Shape):
    center: np.ndarray
    radius: float

    def bounding_sphere(self) -> tuple[np.ndarray, float]:
        return np.asarray(self.center, float), float(self.radius)

    def intersect(self, rays: np.ndarray) -> np.ndarray:
        return _sphere_t(rays, np.asarray(self.center, float), float(self.radius))

    def normals(self, points: np.ndarray) -> np.ndarray:
        result: np.ndarray = (points - np.asarray(self.center, float)) / float(self.radius)
        return result


@dataclass(frozen=True, eq=False)
class Capsule(Shape):
    """A cylinder of radius ``radius`` from ``a`` to ``b`` with hemispherical caps."""

    a: np.ndarray
    b: np.ndarray
    radius: float

    def bounding_sphere(self) -> tuple[np.ndarray, float]:
        a, b = np.asarray(self.a, float), np.asarray(self.b, float)
        return (a + b) / 2, float(np.linalg.norm(b - a) / 2 + self.radius)

    def pixel_window(self, intr: Intrinsics) -> tuple[int, int, int, int] | None:
        # the capsule lies in the convex hull of its two end spheres: union of their windows
        wa = _sphere_window(np.asarray(self.a, float), float(self.radius), intr)
        wb = _sphere_window(np.asarray(self.b, float), float(self.radius), intr)
        if wa == "behind" and wb == "behind":
            return None
        if isinstance(wa, str) or isinstance(wb, str):  # near or crossing the camera plane
            return (0, 0, intr.width, intr.height)
        return _clip_window((min(wa[0], wb[0]), min(wa[1], wb[1]), max(wa[2], wb[2]),
                             max(wa[3], wb[3])), intr)

    def intersect(self, rays: np.ndarray) -> np.ndarray:
        # the closed-form ray-capsule test: the cylinder body first, then the nearer cap
        a, b, r = np.asarray(self.a, float), np.asarray(self.b, float), float(self.radius)
        ba = b - a
        baba = float(ba @ ba)
        if baba < 1e-18:
            return _sphere_t(rays, a, r)
        t_out = np.full(len(rays), np.inf)
        oa = -a
        baoa = float(ba @ oa)
        oaoa = float(oa @ oa)
        bard = rays @ ba
        rdoa = rays @ oa
        qa = baba - bard * bard
        qb = baba * rdoa - baoa * bard
        h = qb * qb - qa * (baba * oaoa - baoa * baoa - r * r * baba)
        cand = np.flatnonzero(h >= 0)
        if cand.size == 0:
            return t_out
        bard_c = bard[cand]
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (-qb[cand] - np.sqrt(h[cand])) / qa[cand]
        y = baoa + t * bard_c
        body = (y > 0) & (y < baba) & np.isfinite(t) & (t > 1e-6)
        t_res = np.where(body, t, np.inf)
        ci = np.flatnonzero(~body)
        if ci.size:
            rd = rays[cand[ci]]
            use_a = ~(y[ci] > 0)
            oc = np.where(use_a[:, None], oa, -b)
            bc = np.einsum("ij,ij->i", rd, oc)
            hc = bc * bc - (np.einsum("ij,ij->i", oc, oc) - r * r)
            tc = np.where(hc > 0, -bc - np.sqrt(np.maximum(hc, 0.0)), np.inf)
            t_res[ci] = np.where(tc > 1e-6, tc, np.inf)
        t_out[cand] = t_res
        return t_out

    def normals(self, points: np.ndarray) -> np.ndarray:
        a, b = np.asarray(self.a, float), np.asarray(self.b, float)
        ba = b - a
        baba = max(float(ba @ ba), 1e-18)
        s = np.clip((points - a) @ ba / baba, 0.0, 1.0)
        result: np.ndarray = (points - (a + np.outer(s, ba))) / float(self.radius)
        return result


@dataclass(frozen=True, eq=False)
class _Oriented(Shape):
    """A bounded shape with a centre and a rotation (columns are its local axes, camera frame)."""

    center: np.ndarray
    rotation: np.ndarray

    def _local_rays(self, rays: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The camera centre and (M, 3) ray directions in the shape's local frame."""
        r = np.asarray(self.rotation, float)
        return r.T @ (-np.asarray(self.center, float)), rays @ r

    def _local_points(self, points: np.ndarray) -> np.ndarray:
        """(K, 3) camera-frame points in the shape's local frame."""
        result: np.ndarray = (points - np.asarray(self.center, float)) @ np.asarray(self.rotation, float)
        return result


@dataclass(frozen=True, eq=False)
class Ellipsoid(_Oriented):
    """Centre, rotation (columns are the local axes in the camera frame) and semi-axes."""

    semi_axes: np.ndarray

    def bounding_sphere(self) -> tuple[np.ndarray, float]:
        return np.asarray(self.center, float), float(np.max(self.semi_axes))

    def intersect(self, rays: np.ndarray) -> np.ndarray:
        s = np.asarray(self.semi_axes, float)
        o, d = self._local_rays(rays)
        o, d = o / s, d / s  # the unit sphere in scaled local coordinates
        return _nearest_root(np.einsum("ij,ij->i", d, d), d @ o, float(o @ o) - 1.0)

    def normals(self, points: np.ndarray) -> np.ndarray:
        s = np.asarray(self.semi_axes, float)
        n = (self._local_points(points) / (s * s)) @ np.asarray(self.rotation, float).T
        result: np.ndarray = n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-12)
        return result


@dataclass(frozen=True, eq=False)
class Box3(_Oriented):
    """An oriented box: centre, rotation (columns = local axes), half extents."""

    half_extents: np.ndarray

    def bounding_sphere(self) -> tuple[np.ndarray, float]:
        return np.asarray(self.center, float), float(np.linalg.norm(self.half_extents))

    def intersect(self, rays: np.ndarray) -> np.ndarray:
        e = np.asarray(self.half_extents, float)
        o, d = self._local_rays(rays)
        m = len(rays)
        tmin = np.full(m, -np.inf)
        tmax = np.full(m, np.inf)
        with np.errstate(divide="ignore", invalid="ignore"):
            for k in range(3):  # slab by slab on 1-D arrays
                dk = d[:, k]
                inv = 1.0 / np.where(np.abs(dk) < 1e-12, 1e-12, dk)
                a = (-e[k] - o[k]) * inv
                b = (e[k] - o[k]) * inv
                np.maximum(tmin, np.minimum(a, b), out=tmin)
                np.minimum(tmax, np.maximum(a, b), out=tmax)
        hit = (tmax >= tmin) & (tmax > 1e-6)
        return np.where(hit, np.where(tmin > 1e-6, tmin, tmax), np.inf)

    def normals(self, points: np.ndarray) -> np.ndarray:
        r = np.asarray(self.rotation, float)
        e = np.asarray(self.half_extents, float)
        local = self._local_points(points)
        score = np.abs(local) / e
        # at an edge two faces tie; keep the one that faces the camera (rays leave the origin)
        facing = (np.sign(local) * (points @ r)) < 0
        k = np.argmax(score - 10.0 * ~facing, axis=1)
        n_local = np.zeros_like(local)
        rows = np.arange(len(local))
        n_local[rows, k] = np.sign(local[rows, k])
        result: np.ndarray = n_local @ r.T
        return result


@dataclass(frozen=True, eq=False)
class Plane3(Shape):
    """An infinite plane through ``point`` with ``normal`` (either side may face the camera)."""

    point: np.ndarray
    normal: np.ndarray

    def bounding_sphere(self) -> None:
        return None

    def _facing_normal(self) -> np.ndarray:
        n = np.asarray(self.normal, float)
        n = n / np.linalg.norm(n)
        result: np.ndarray = -n if float(np.asarray(self.point, float) @ n) > 0 else n
        return result

    def intersect(self, rays: np.ndarray) -> np.ndarray:
        n = self._facing_normal()
        denom = rays @ n.astype(rays.dtype)
        with np.errstate(divide="ignore", invalid="ignore"):
            t = np.float64(np.asarray(self.point, float) @ n) / denom
        return np.where((np.abs(denom) > 1e-9) & (t > 1e-6), t, np.inf)

    def normals(self, points: np.ndarray) -> np.ndarray:
        return np.broadcast_to(self._facing_normal(), points.shape)



def _sphere_window(center: np.ndarray, radius: float,
                   intr: Intrinsics) -> tuple[int, int, int, int] | Literal["behind", "full"]:
    """Unclipped conservative pixel window of a sphere, ``"behind"`` or ``"full"``."""
    cz = float(center[2])
    if cz + radius <= 1e-3:
        return "behind"
    if cz - radius <= 0.05:
        return "full"
    zs = np.array([cz - radius, cz + radius])
    # x/z and y/z are monotonic in each variable, so the box corners bound the projection
    xs = np.array([center[0] - radius, center[0] + radius])
    ys = np.array([center[1] - radius, center[1] + radius])
    us = intr.fx * (xs[:, None] / zs[None, :]) + intr.cx
    vs = intr.fy * (ys[:, None] / zs[None, :]) + intr.cy
    return (int(np.floor(us.min())) - 1, int(np.floor(vs.min())) - 1,
            int(np.ceil(us.max())) + 2, int(np.ceil(vs.max())) + 2)


def _clip_window(win: tuple[int, int, int, int] | Literal["behind", "full"],
                 intr: Intrinsics) -> tuple[int, int, int, int] | None:
    if isinstance(win, str):
        if win not in ("behind", "full"):
            raise ValueError(f"pixel window must be a (u0, v0, u1, v1) tuple, 'behind' or 'full', got {win!r}")
        return None if win == "behind" else (0, 0, intr.width, intr.height)
    u0, v0, u1, v1 = win
    u0, v0 = max(u0, 0), max(v0, 0)
    u1, v1 = min(u1, intr.width), min(v1, intr.height)
    if u1 <= u0 or v1 <= v0:
        return None
    return (u0, v0, u1, v1)


def _pixel_window(center: np.ndarray, radius: float, intr: Intrinsics) -> tuple[int, int, int, int] | None:
    """Conservative clipped pixel window of a bounding sphere; None when it cannot be seen."""
    return _clip_window(_sphere_window(center, radius, intr), intr)
