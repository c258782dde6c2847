"""The seed's plane sweeps: the paper's (section III-B) and the public reference implementation's.

See :mod:`deixis.direction.hand_geometry` for how the methods use them.
"""

from __future__ import annotations

import numpy as np

from deixis.errors import InputError

__all__ = ["plane_sweep_paper", "plane_sweep_reference"]


def _fullest_plane(s: np.ndarray, positions: np.ndarray, half_width: float) -> np.ndarray:
    """Mask of the points within ``half_width`` of the plane position holding the most points."""
    near = np.abs(s[:, None] - positions[None, :]) < half_width
    best = int(np.argmax(near.sum(axis=0)))
    return np.asarray(near[:, best], dtype=bool)


def plane_sweep_paper(points: np.ndarray, axes: np.ndarray, *, n2: int = 4, eps2: float = 0.33,
                      n3: int = 3, eps3: float = 0.33) -> np.ndarray:
    """The paper's selection ``H2 & H3`` as a boolean mask over ``points``.

    ``n`` planes span the outermost points (positions ``min + k * delta``, ``k = 0..n-1``,
    ``delta = range / (n - 1)``), a point is near a plane when closer than ``eps * delta``.
    """
    if n2 < 2 or n3 < 2:
        raise InputError(f"n2 and n3 must be >= 2 planes, got n2={n2}, n3={n3}")
    masks = []
    for axis, n, eps in ((axes[:, 1], n2, eps2), (axes[:, 2], n3, eps3)):
        s = points @ axis
        lo, hi = float(s.min()), float(s.max())
        delta = (hi - lo) / (n - 1)
        if delta <= 0:
            masks.append(np.ones(len(points), bool))
            continue
        masks.append(_fullest_plane(s, lo + delta * np.arange(n), eps * delta))
    return masks[0] & masks[1]


def _crowded_slab(points: np.ndarray, normal: np.ndarray, division: int, divisor: float) -> np.ndarray:
    s = points @ normal
    lo, hi = float(s.min()), float(s.max())
    inc = (hi - lo) / division
    if inc <= 0 or division < 2:
        return np.ones(len(points), bool)
    return _fullest_plane(s, lo + inc * np.arange(1, division), inc / divisor)


def plane_sweep_reference(points: np.ndarray, axes: np.ndarray, *, n_first: int = 4,
                          div_first: int = 3, n_second: int = 3, div_second: int = 3,
                          min_refined_points: int = 10) -> tuple[np.ndarray, list[str]]:
    """The reference implementation's selection, with its retry loop.

    Returns:
        (mask over ``points``, notes on retries).
    """
    notes: list[str] = []
    n1, k1 = n_first, div_first
    counter = 0
    while True:
        slab = _crowded_slab(points, axes[:, 2], n1, k1)
        sub = np.flatnonzero(slab)
        inner = _crowded_slab(points[sub], axes[:, 1], n_second, div_second)
        mask = np.zeros(len(points), bool)
        mask[sub[inner]] = True
        if mask.sum() >= min_refined_points:
            return mask, notes
        if counter % 2 == 0:
            n1 -= 1
        else:
            k1 = max(k1 - 1, 1)
        notes.append(f"retry {counter + 1}: planes={n1}, divisor={k1}")
        if n1 <= 1:
            return mask, notes
        counter += 1
