"""The direction methods' shared building blocks: principal axes of a point set (eigenvector
signs fixed by the third moment, so that everything built on them rotates with the points), the
sign of an axis (away from the arm, away from the human, toward the thin end) and the plain
principal axis."""

from __future__ import annotations

from typing import Any

import numpy as np

from deixis._numeric import median, norm3, sub_rows

__all__ = ["eigh_sym", "mean_and_eigenvalues", "orient_direction", "pca_axis", "principal_axes", "thin_end_sign"]


# ``np.linalg.eigh`` calls this LAPACK kernel after argument checks and inside an errstate
# context that together cost more than solving a 3x3 system; called directly it gives the same
# numbers (the same routine on the same matrix). It is a private numpy name: it is used only when
# it exists and gives np.linalg.eigh's answer on a test matrix at import.


def _private_eigh() -> Any:
    fn = getattr(getattr(np.linalg, "_umath_linalg", None), "eigh_lo", None)
    if fn is None:
        return None
    a = np.array([[2.0, 0.3, -0.1], [0.3, 1.0, 0.2], [-0.1, 0.2, 0.5]])
    try:
        w, v = fn(a, signature="d->dd")
        w0, v0 = np.linalg.eigh(a)
        return fn if np.array_equal(w, w0) and np.array_equal(v, v0) else None
    except Exception:  # a numpy whose private kernel changed: the public eigh is used
        return None


_EIGH_LO = _private_eigh()


_DESCENDING = [2, 1, 0]


def eigh_sym(a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``np.linalg.eigh`` of a finite real symmetric (M, M) float64 matrix, faster.

    Returns:
        eigenvalues (M,) ascending and eigenvectors (M, M) as columns, exactly as
        ``np.linalg.eigh(a)`` (which is used, and raises, should LAPACK not converge).
    """
    if _EIGH_LO is not None:
        w, v = _EIGH_LO(a, signature="d->dd")
        if w[0] == w[0]:  # not NaN: converged
            return w, v
    w, v = np.linalg.eigh(a)
    return w, v


def principal_axes(points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Mean, eigenvalues (descending) and eigenvectors (columns v1, v2, v3) of the covariance.

    The covariance is normalised by N (as PCL's ``computeMeanAndCovarianceMatrix``).

    Args:
        points: (N, 3) float metres.

    Returns:
        mean (3,), eigenvalues (3,) m^2, eigenvectors (3, 3) with ``vecs[:, i]`` for ``v_{i+1}``.
    """
    return _principal(points, True)


def mean_and_eigenvalues(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The mean and eigenvalues of :func:`principal_axes`, without fixing the eigenvectors'
    signs (which costs a pass over the points)."""
    mean, vals, _ = _principal(points, False)
    return mean, vals


def _principal(points: np.ndarray, fix_signs: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    p = np.asarray(points, dtype=np.float64)
    n = p.shape[0]
    # sums as matrix products (BLAS): a column mean of (N, 3) is several times slower
    ones = np.ones(n)
    mean = ones @ p / n
    q = sub_rows(p, mean)
    cov = q.T @ q / n
    vals, vecs = eigh_sym(cov)
    # LAPACK's eigenvalues ascend: descending is the reverse (what a stable argsort gives)
    vals, vecs = vals[::-1], vecs[:, _DESCENDING]
    if fix_signs:
        # an eigenvector's sign is arbitrary; fix it by the sign of the third moment along it,
        # so that everything built on the axes (plane sweeps, ties between planes) rotates
        # with the points
        t = q @ vecs
        t3 = t * t
        t3 *= t  # not ``t ** 3``: numpy's float power is ~30x slower
        skew = ones @ t3
        vecs = vecs * np.where(skew < 0, -1.0, 1.0)
    return mean, np.maximum(vals, 0.0), vecs


def thin_end_sign(points: np.ndarray, axis: np.ndarray, center: np.ndarray) -> float:
    """+1 when the end of ``points`` along ``axis`` is narrower than the other end, else -1.

    The cross-section is the median distance to the axis of the outer 25% of points at each end.
    Returns 0 when the ends differ by less than 10% (undecided).
    """
    q = points - center
    t = q @ axis
    radial2 = np.einsum("ij,ij->i", q, q) - t * t
    n = len(t)
    k = max(n // 4, 1)
    order = t.argpartition((k - 1, n - k))
    # medians of the squared radial distance at each end (same order as of the distance)
    r_lo = float(np.sqrt(max(median(radial2[order[:k]]), 0.0)))
    r_hi = float(np.sqrt(max(median(radial2[order[n - k:]]), 0.0)))
    if max(r_hi, r_lo) <= 0 or abs(r_hi - r_lo) < 0.1 * max(r_hi, r_lo):
        return 0.0
    return 1.0 if r_hi < r_lo else -1.0


def orient_direction(direction: np.ndarray, hand_center: np.ndarray,
                     human_center: np.ndarray | None, points: np.ndarray,
                     arm_point: np.ndarray | None = None) -> tuple[np.ndarray, bool, str]:
    """Fix the sign of an axis.

    In order of preference: away from ``arm_point`` (a point on the arm side of the hand: the
    wrist, or where the arm leaves the hand box); away from the human centre (the seed's rule);
    toward the thin end of the hand.

    Returns:
        (direction, sign_resolved, sign_source) with source ``"arm"``, ``"human"``,
        ``"thin_end"`` or ``"none"``; resolved is True for the first two.
    """
    d = direction / norm3(direction)
    for ref, source in ((arm_point, "arm"), (human_center, "human")):
        if ref is None:
            continue
        h = hand_center - np.asarray(ref, dtype=np.float64)
        if norm3(h) > 1e-6 and abs(float(h @ d)) > 1e-9:
            return (d if h @ d > 0 else -d), True, source
    s = thin_end_sign(points, d, hand_center)
    if s != 0:
        return d * s, False, "thin_end"
    return d, False, "none"


def pca_axis(points: np.ndarray) -> np.ndarray:
    """The principal eigenvector of (N, 3) points."""
    return principal_axes(points)[2][:, 0]
