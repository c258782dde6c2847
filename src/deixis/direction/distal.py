"""``distal_line``: a direction method that isolates the pointing part of the hand (beyond the
seed).

Plane sweeps through the whole hand often land near plain PCA when a fist (or a forearm caught
in the box) dominates the points. This method:

1. orients the segment's principal axis (away from the human, else toward the thin end) and
   takes the *tip*: the centroid of the outermost 1% of points along it;
2. keeps the *hand*: points within ``hand_length_m`` (19 cm) of the tip, which drops the forearm;
3. tells a flat hand from a protruding finger: the lateral width near the tip under
   ``flat_ratio`` of the width behind it means a finger; a flat hand keeps the hand's axis;
4. for a finger, fits the line through the tip by 1-point RANSAC in a ``cone_deg`` cone (every
   candidate line passes through the tip and one point; the one with the most points within
   ``finger_radius_m`` plus twice the sensor's axial noise wins, so the knuckle row cannot),
   then refits it to its inliers by plain PCA ``refine`` times. (A noise-whitened fit was tried
   and measured slightly worse, so it is not used.)

The sensor's axial noise, with its quantisation step, comes from the noise model. The direction
returned is unit, pointing end first.
"""

from __future__ import annotations

import numpy as np

from deixis._numeric import mean0, norm3, norms3, partitioned
from deixis.direction.axes import eigh_sym, orient_direction
from deixis.noise import NoiseModel, get_noise_model

__all__ = ["distal_line"]


def _noise_sigmas(center: np.ndarray, noise: str | NoiseModel) -> tuple[float, np.ndarray]:
    """The sensor's axial noise sigma (m) at the depth of the points' ``center`` and their unit
    viewing ray."""
    z = float(max(center[2], 0.1))
    model = get_noise_model(noise)
    # random noise and the sensor's quantisation step (step^2 / 12), from the noise model
    sigma_ax = float(model.effective_sigma(np.array([z]), np.array([0.0]))[0])
    ray = center / max(norm3(center), 1e-9)
    return sigma_ax, ray


def _eig(points: np.ndarray, mean: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Eigenvalues (descending) and eigenvectors (columns) of the covariance, signs arbitrary
    (every use here orients them; :func:`principal_axes` also fixes signs, which costs more);
    ``mean`` is the points' mean when already known."""
    q = points - (mean0(points) if mean is None else mean)
    vals, vecs = eigh_sym(q.T @ q / len(points))
    return vals[::-1], vecs[:, ::-1]


def _quantile(x: np.ndarray, q: float) -> float:
    """The ``q`` quantile by partial sort (nearest rank; np.quantile costs ~10x more here)."""
    k = int(round(q * (len(x) - 1)))
    return float(partitioned(x, k)[k])


def _full_mask(n: int, keep: np.ndarray | None, idx: np.ndarray) -> np.ndarray:
    """A mask over all ``n`` points from indices into the (possibly subsampled) ones."""
    mask = np.zeros(n, bool)
    mask[idx if keep is None else keep[idx]] = True
    return mask


def _tip(points: np.ndarray, direction: np.ndarray) -> np.ndarray:
    t = points @ direction
    return np.asarray(mean0(points[t >= _quantile(t, 0.99)]), dtype=np.float64)


def _lateral_width(points: np.ndarray, center: np.ndarray, axis: np.ndarray, ray: np.ndarray) -> float:
    """Width across ``axis`` in the image plane (depth noise does not inflate it)."""
    w = np.array([axis[1] * ray[2] - axis[2] * ray[1], axis[2] * ray[0] - axis[0] * ray[2],
                  axis[0] * ray[1] - axis[1] * ray[0]])  # the cross product (np.cross is slow)
    nw = norm3(w)
    if nw < 1e-6 or len(points) < 3:
        return float("nan")
    s = (points - center) @ (w / nw)
    # both quantiles (nearest rank, as _quantile) from one partial sort
    k_lo, k_hi = int(round(0.1 * (len(s) - 1))), int(round(0.9 * (len(s) - 1)))
    part = partitioned(s, (k_lo, k_hi))
    return float(part[k_hi]) - float(part[k_lo])


def distal_line(points: np.ndarray, axes: np.ndarray, *, human_center: np.ndarray | None = None,
                arm_point: np.ndarray | None = None,
                noise: str | NoiseModel = "kinect", focal_px: float = 525.0,
                hand_length_m: float = 0.19, finger_length_m: float = 0.075,
                finger_radius_m: float = 0.011, cone_deg: float = 25.0,
                flat_ratio: float = 0.5, plate_ratio: float = 0.5, refine: int = 2,
                candidates: int = 160, score_points: int = 800, max_points: int = 2500, seed: int = 0,
                ) -> tuple[np.ndarray, list[str], np.ndarray | None]:
    """Select the pointing part and fit it (see the module docstring).

    Returns:
        (mask of the points the direction was fitted to, notes, direction (3,) oriented toward
        the fingertip, or None to let the caller take the principal axis of the mask).
    """

    notes: list[str] = []
    full = points
    if len(points) > max_points:
        # a close hand has thousands of points: a seeded subset keeps the finger resolved
        sub_idx = np.random.default_rng(seed).choice(len(points), max_points, replace=False)
        sub_idx.sort()
        points = points[sub_idx]
    else:
        sub_idx = None
    mean = mean0(points)
    d0, _, _ = orient_direction(axes[:, 0], mean, human_center, points, arm_point)
    # 1. the hand without the forearm: points within a hand length of the tip
    tip = _tip(points, d0)
    rel0 = points - tip
    hand_idx = (norms3(rel0) <= hand_length_m).nonzero()[0]
    if hand_idx.size < 8:
        notes.append("hand region too small; used the whole segment")
        return np.ones(len(full), bool), notes, None
    hand = points[hand_idx]
    hand_mean = mean0(hand)
    hand_lam, hand_axes = _eig(hand, hand_mean)
    a1 = hand_axes[:, 0]
    if hand_lam[1] > plate_ratio * hand_lam[0] and abs(hand_axes[:, 1] @ d0) > abs(a1 @ d0):
        # a plate (flat fingers seen without the palm): of its two in-plane axes take the one
        # the whole segment (hand and forearm) runs along
        a1 = hand_axes[:, 1]
        notes.append("hand region is a plate: in-plane axis chosen by the forearm")
    a1 = a1 if a1 @ d0 >= 0 else -a1
    tip = _tip(hand, a1)
    sigma_ax, ray = _noise_sigmas(hand_mean, noise)
    # 2. one finger or a flat hand? compare the width near the tip with the width behind it
    t = (hand - tip) @ a1
    distal = hand[t > -0.05]
    middle = hand[(t < -0.08) & (t > -0.15)]
    w_d = _lateral_width(distal, tip, a1, ray)
    w_m = _lateral_width(middle, tip, a1, ray)
    if not (np.isfinite(w_d) and np.isfinite(w_m)) or w_d >= flat_ratio * w_m:
        notes.append("flat hand (or no finger stands out): the hand's principal axis")
        return _full_mask(len(full), sub_idx, hand_idx), notes, a1
    # 3. the finger: a thin cylinder from the tip, within a cone around the hand axis
    rel = hand - tip
    dist = norms3(rel)
    r_in = finger_radius_m + 2.0 * sigma_ax
    ok_dir = (dist > 0.03) & (rel @ -a1 > np.cos(np.radians(cone_deg)) * dist)
    far = ok_dir.nonzero()[0]
    if far.size < 3:
        notes.append("no finger candidates in the cone; used the hand axis")
        return _full_mask(len(full), sub_idx, hand_idx), notes, a1
    rng = np.random.default_rng(seed)
    cand = far if far.size <= candidates else rng.choice(far, candidates, replace=False)
    dirs = rel[cand] / dist[cand, None]
    # score the candidate lines on at most `score_points` points, then take the best line's
    # inliers among all points
    sub = np.arange(len(hand)) if len(hand) <= score_points else rng.choice(len(hand), score_points, replace=False)
    along = rel[sub] @ dirs.T
    radial2 = (dist[sub] * dist[sub])[:, None] - along**2
    inl = (radial2 < r_in * r_in) & (along > -0.01) & (along < finger_length_m)
    best_dir = dirs[int(np.argmax(inl.sum(axis=0)))]
    along_b = rel @ best_dir
    finger = ((dist * dist - along_b**2) < r_in * r_in) & (along_b > -0.01) & (along_b < finger_length_m)
    if finger.sum() < 5:
        notes.append("finger line has fewer than 5 points; used the hand axis")
        return _full_mask(len(full), sub_idx, hand_idx), notes, a1
    pf = hand[finger]
    c = mean0(pf)  # the finger points' centre: of the line fit, then of the next refinement
    axis = _eig(pf, c)[1][:, 0]
    axis = axis if axis @ a1 >= 0 else -axis
    # 4. refine: keep the points close to the fitted line over one finger length, refit
    r_keep = 0.8 * finger_radius_m + sigma_ax
    for _ in range(refine):
        rel_c = hand - c
        tt = rel_c @ axis
        rad2 = np.einsum("ij,ij->i", rel_c, rel_c) - tt * tt
        t_tip = _quantile(tt[finger], 0.98)
        keep = (rad2 < r_keep * r_keep) & (tt > t_tip - finger_length_m) & (tt <= t_tip + 0.01)
        if keep.sum() < 5:
            break
        finger = keep
        pf = hand[finger]
        c = mean0(pf)
        new = _eig(pf, c)[1][:, 0]
        axis = new if new @ axis >= 0 else -new
    return _full_mask(len(full), sub_idx, hand_idx[finger]), notes, axis
