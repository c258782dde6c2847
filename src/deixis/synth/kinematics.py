"""Vector and two-link arm geometry of the synthetic person (world frame, metres)."""

from __future__ import annotations

import numpy as np

__all__ = ["perpendicular", "reachable", "rotate", "two_link_elbow", "unit"]


def rotate(v: np.ndarray, axis: np.ndarray, angle_rad: float) -> np.ndarray:
    """Rotate ``v`` about ``axis`` by ``angle_rad`` (Rodrigues)."""
    k = np.asarray(axis, float)
    nk = np.linalg.norm(k)
    if nk < 1e-12 or angle_rad == 0.0:
        return np.asarray(v, float).copy()
    k = k / nk
    v = np.asarray(v, float)
    c, s = np.cos(angle_rad), np.sin(angle_rad)
    out: np.ndarray = v * c + np.cross(k, v) * s + k * (k @ v) * (1 - c)
    return out


def unit(v: np.ndarray) -> np.ndarray:
    """``v`` scaled to unit length."""
    out: np.ndarray = np.asarray(v, float) / np.linalg.norm(v)
    return out


def perpendicular(v: np.ndarray, hint: np.ndarray) -> np.ndarray:
    """A unit vector perpendicular to ``v`` and to ``hint`` (another perpendicular when they are
    parallel)."""
    p = np.cross(v, hint)
    if np.linalg.norm(p) < 1e-6:
        p = np.cross(v, np.array([1.0, 0.0, 0.0]) if abs(v[0]) < 0.9 else np.array([0, 1.0, 0]))
    return unit(p)


def reachable(shoulder: np.ndarray, wrist: np.ndarray, max_len: float) -> np.ndarray:
    """``wrist`` pulled back toward ``shoulder`` to within the arm's length ``max_len``."""
    v = wrist - shoulder
    dist = np.linalg.norm(v)
    if dist > 0.999 * max_len:
        out: np.ndarray = shoulder + v / dist * 0.999 * max_len
        return out
    return wrist


def two_link_elbow(shoulder: np.ndarray, wrist: np.ndarray, l1: float, l2: float,
                    pole: np.ndarray) -> np.ndarray:
    """Elbow of a two-link arm reaching ``wrist``, bent toward ``pole`` (e.g. down)."""
    v = wrist - shoulder
    dist = max(float(np.linalg.norm(v)), 1e-6)
    w = v / dist
    dist = min(dist, l1 + l2 - 1e-6)
    x = (l1 * l1 - l2 * l2 + dist * dist) / (2 * dist)
    hgt = np.sqrt(max(l1 * l1 - x * x, 0.0))
    side = pole - (pole @ w) * w
    side = side / np.linalg.norm(side) if np.linalg.norm(side) > 1e-9 else perpendicular(w, pole)
    elbow: np.ndarray = shoulder + w * x + side * hgt
    return elbow
