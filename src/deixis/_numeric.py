"""Exact, faster stand-ins for numpy reductions on the small arrays of the per-hand hot path.

Each gives the same number as the numpy function it replaces (same operations in the same
order); only the wrapper's checks and temporary arrays are saved.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["clip_unit", "mean0", "median", "norm3", "norms3", "partitioned", "sub_rows"]


def clip_unit(x: float) -> float:
    """``np.clip(x, -1, 1)`` of a float (NaN stays NaN)."""
    return 1.0 if x > 1.0 else -1.0 if x < -1.0 else x


def partitioned(x: np.ndarray, kth: int | tuple[int, ...]) -> np.ndarray:
    """``np.partition(x, kth)`` of a 1-D array: a copy, partially sorted in place."""
    a = x.copy()
    a.partition(kth)
    return a


def median(x: np.ndarray) -> float:
    """``np.median`` of a 1-D array without NaN, by partial sort (its checks cost as much again)."""
    n = len(x)
    k = n // 2
    if n % 2:
        return float(partitioned(x, k)[k])
    part = partitioned(x, (k - 1, k))
    return float(np.mean(part[k - 1 : k + 1]))  # as np.median: the mean in the array's dtype


def mean0(x: np.ndarray) -> np.ndarray:
    """``x.mean(axis=0)`` of a non-empty float array: the same sum (``np.add.reduce``) and
    division, without the wrapper (which costs ~4 us, more than the sum of a few hundred rows)."""
    return np.add.reduce(x, axis=0) / len(x)  # type: ignore[no-any-return]


def norms3(x: np.ndarray) -> np.ndarray:
    """``np.linalg.norm(x, axis=1)`` of an (N, 3) float array, by columns.

    numpy sums a short last axis left to right, ``(x0^2 + x1^2) + x2^2`` (pinned by
    ``tests/test_numeric.py``), but through a slow loop over the rows; three column operations
    give the same numbers several times faster.
    """
    x0, x1, x2 = x[:, 0], x[:, 1], x[:, 2]
    return np.sqrt((x0 * x0 + x1 * x1) + x2 * x2)  # type: ignore[no-any-return]


def sub_rows(x: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``x - v`` of an (N, D) array and a (D,) row: by columns for many rows, where numpy's
    broadcast of the short row costs several times more (the same numbers either way)."""
    if len(x) < 1000:
        return x - v  # type: ignore[no-any-return]
    out = np.empty(x.shape, np.result_type(x, v))
    for j in range(x.shape[1]):
        np.subtract(x[:, j], v[j], out=out[:, j])
    return out


def norm3(v: np.ndarray) -> float:
    """``np.linalg.norm`` of a 1-D vector (it is ``sqrt(v @ v)``, in the vector's precision)."""
    sq = v @ v
    return math.sqrt(sq) if type(sq) is np.float64 else float(np.sqrt(sq))
