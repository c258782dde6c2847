"""``distal_line``: a direction method that isolates the pointing part and fits it as a depth
sensor sees it (beyond the seed).

Plane sweeps through the whole hand often land near plain PCA when a fist (or a forearm caught
in the box) dominates the points. This method:

1. orients the segment's principal axis (away from the human, else toward the thin end) and
   takes the *tip*: the centroid of the outermost 1% of points along it;
2. keeps the *distal region*: points within ``reach_m`` (12 cm, a finger and a half) of the tip;
3. finds the finger by 1-point RANSAC: every candidate line passes through the tip and one
   region point; the line with the most points within ``finger_radius_m`` plus twice the
   sensor's axial noise wins (the knuckle row cannot win: it does not pass through the tip);
4. fits the inliers by *noise-whitened* total least squares: the points are scaled by the
   inverse square root of the sensor's noise covariance (axial sigma along the viewing ray,
   lateral sigma of half a pixel across it), their principal axis is found there and mapped
   back. For Gaussian noise of that covariance this is the maximum-likelihood line; plain PCA
   instead tilts toward the viewing ray as axial noise grows with distance.

The direction returned is unit, pointing end first.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from deixis.noise import NoiseModel, get_noise_model

__all__ = ["distal_line", "whitened_axis"]


def _noise_sigmas(points: np.ndarray, noise: str | NoiseModel, focal_px: float) -> tuple[float, float, np.ndarray]:
    center = points.mean(axis=0)
    z = float(max(center[2], 0.1))
    model = get_noise_model(noise)
    sigma_ax = float(model.sigma(np.array([z]), np.array([0.0]))[0])
    # disparity quantisation of structured-light sensors adds step^2/12 (Kinect: 2.85e-3 z^2)
    sigma_ax = float(np.hypot(sigma_ax, 2.85e-3 * z * z / np.sqrt(12)))
    sigma_lat = 0.5 * z / focal_px
    ray = center / max(np.linalg.norm(center), 1e-9)
    return sigma_ax, sigma_lat, ray


def whitened_axis(points: np.ndarray, sigma_ax: float, sigma_lat: float, ray: np.ndarray) -> np.ndarray:
    """Principal axis of ``points`` after whitening by the anisotropic noise covariance.

    Args:
        points: (N, 3) metres.
        sigma_ax: noise sigma along ``ray`` (m); sigma_lat: noise sigma across it (m).
        ray: (3,) unit viewing direction.

    Returns:
        (3,) unit axis in the original frame (sign arbitrary).
    """
    r = ray / np.linalg.norm(ray)
    # W = Sigma^(-1/2) = (1/s_lat) (I - r r^T) + (1/s_ax) r r^T
    w = (np.eye(3) - np.outer(r, r)) / sigma_lat + np.outer(r, r) / sigma_ax
    q = (points - points.mean(axis=0)) @ w.T
    _, _, vt = np.linalg.svd(q, full_matrices=False)
    axis_w = vt[0]
    # a direction maps back through W^-1
    winv = (np.eye(3) - np.outer(r, r)) * sigma_lat + np.outer(r, r) * sigma_ax
    axis = winv @ axis_w
    return axis / np.linalg.norm(axis)


def _tip(points: np.ndarray, direction: np.ndarray) -> np.ndarray:
    t = points @ direction
    return points[t >= np.quantile(t, 0.99)].mean(axis=0)


def distal_line(points: np.ndarray, axes: np.ndarray, *, human_center: np.ndarray | None = None,
                noise: str | NoiseModel = "kinect", focal_px: float = 525.0,
                hand_length_m: float = 0.20, finger_length_m: float = 0.09,
                finger_radius_m: float = 0.011, cone_deg: float = 25.0,
                candidates: int = 160, seed: int = 0,
                **_: Any) -> tuple[np.ndarray, list[str], np.ndarray | None]:
    """Select the pointing part and fit it (see the module docstring).

    Returns:
        (mask of the inlier points, notes, direction (3,) oriented away from the hand, or None
        to let the caller take the principal axis of the mask).
    """
    from deixis.direction.hand_geometry import orient_direction, principal_axes

    notes: list[str] = []
    mean = points.mean(axis=0)
    d0, _, _ = orient_direction(axes[:, 0], mean, human_center, points)
    # 1. the hand without the forearm: points within a hand length of the tip
    tip = _tip(points, d0)
    hand_idx = np.flatnonzero(np.linalg.norm(points - tip, axis=1) <= hand_length_m)
    if hand_idx.size < 8:
        notes.append("hand region too small; used the whole segment")
        return np.ones(len(points), bool), notes, None
    _, _, hand_axes = principal_axes(points[hand_idx])
    a1 = hand_axes[:, 0] if hand_axes[:, 0] @ d0 >= 0 else -hand_axes[:, 0]
    tip = _tip(points[hand_idx], a1)
    # 2. the finger: a thin cylinder from the tip, within a cone around the hand axis
    rel = points[hand_idx] - tip
    dist = np.linalg.norm(rel, axis=1)
    sigma_ax, sigma_lat, ray = _noise_sigmas(points[hand_idx], noise, focal_px)
    r_in = finger_radius_m + 2.0 * sigma_ax
    back = -a1
    ok_dir = (dist > 0.03) & (rel @ back > np.cos(np.radians(cone_deg)) * dist)
    far = np.flatnonzero(ok_dir)
    if far.size < 3:
        notes.append("no finger candidates in the cone; used the hand axis")
        mask = np.zeros(len(points), bool)
        mask[hand_idx] = True
        return mask, notes, a1
    rng = np.random.default_rng(seed)
    cand = far if far.size <= candidates else rng.choice(far, candidates, replace=False)
    dirs = rel[cand] / dist[cand, None]
    along = rel @ dirs.T
    radial2 = (dist * dist)[:, None] - along**2
    inl = (radial2 < r_in * r_in) & (along > -0.01) & (along < finger_length_m)
    best = int(np.argmax(inl.sum(axis=0)))
    inliers = hand_idx[inl[:, best]]
    mask = np.zeros(len(points), bool)
    if inliers.size < 5:
        notes.append("finger line has fewer than 5 points; used the hand axis")
        mask[hand_idx] = True
        return mask, notes, a1
    mask[inliers] = True
    axis = whitened_axis(points[inliers], sigma_ax, sigma_lat, ray)
    if axis @ a1 < 0:
        axis = -axis
    return mask, notes, axis
