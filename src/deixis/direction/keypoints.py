"""``keypoint_line``: the finger axis from 2D hand landmarks lifted with depth (beyond the seed).

A hand-landmark detector (MediaPipe Hands: landmarks 5 ``INDEX_FINGER_MCP`` and 8
``INDEX_FINGER_TIP``) says where the index finger is in the image, which is exactly what depth
geometry alone finds hardest: telling the finger from the knuckles, the thumb, a cuff or the
forearm. This method:

1. keeps the hand-segment points whose pixels lie within a finger's radius (at their depth,
   plus ``margin_px``) of the 2D segment MCP -> TIP (a little beyond both ends);
2. fits them as a 3D line (PCA, then one trimmed refit), oriented from the MCP to the tip;
3. lifts the keypoints with a *length prior*: the tip where depth sees it, the knuckle on its
   viewing ray one finger length away; for a finger near end-on (short in the image) this
   is what fixes how much it points at the camera; the two lines are averaged with weights
   from their uncertainties;
4. uses the *interpretation plane* (the plane through the camera centre and the two
   keypoints' viewing rays, which holds the true finger axis up to keypoint noise): the
   out-of-plane part of the depth line is shrunk toward the plane by the ratio of the two
   uncertainties (the plane's, about ``sigma_px * sqrt(2) / length_px``, against the line
   fit's), so a long 2D finger sets the azimuth and depth sets how much it points at the
   camera, while a short (end-on) 2D finger leaves the depth line as it is.

Without keypoints (or with too few finger points) it falls back to ``distal_line``, with a note.

The sign comes from the keypoints (MCP -> tip), so it is resolved without a human or arm.
"""

from __future__ import annotations

import inspect
import math
from typing import Any

import numpy as np

from deixis._numeric import clip_unit, mean0, norm3, norms3, partitioned, sub_rows
from deixis.camera import Intrinsics
from deixis.direction.axes import eigh_sym, principal_axes
from deixis.direction.distal import distal_line
from deixis.noise import NoiseModel

__all__ = ["CANDIDATES", "KEYPOINT_CONTEXT", "frame_angles", "frame_angles_many", "keypoint_frame", "keypoint_line",
           "keypoint_line_frame"]

#: The candidate lines whose angles in the keypoint frame ``keypoint_line`` reports in its info
#: (``th_<name>`` toward the camera, ``ph_<name>`` out of the interpretation plane, degrees).
CANDIDATES = ("pca", "reg", "len", "plane", "geo", "final")

#: Context arguments this method reads (set by :func:`deixis.direction.estimate_direction`).
KEYPOINT_CONTEXT = ("pixels_uv", "index_mcp_px", "index_tip_px", "intrinsics")


def keypoint_frame(mcp_px: np.ndarray, tip_px: np.ndarray, intrinsics: Intrinsics) -> np.ndarray | None:
    """(3, 3) rows ``e_img, e_cam, n`` of the frame two 2D keypoints define (camera frame).

    ``e_cam`` points from the finger toward the camera (minus the mean viewing ray), ``e_img``
    is the knuckle -> tip direction seen in the image (perpendicular to ``e_cam``, in the
    interpretation plane), ``n`` the plane's normal. None when the keypoints coincide.
    """
    fx, fy, cx, cy = intrinsics.fx, intrinsics.fy, intrinsics.cx, intrinsics.cy
    m = np.asarray(mcp_px, dtype=np.float64).reshape(2)
    t = np.asarray(tip_px, dtype=np.float64).reshape(2)
    r = np.array([[(m[0] - cx) / fx, (m[1] - cy) / fy, 1.0], [(t[0] - cx) / fx, (t[1] - cy) / fy, 1.0]])
    r /= np.sqrt((r * r).sum(axis=1))[:, None]
    c = r[0] + r[1]
    c /= math.sqrt(float(c @ c))
    e = r[1] - r[0]
    e -= float(e @ c) * c
    ne = math.sqrt(float(e @ e))
    if ne < 1e-9:
        return None
    e /= ne
    return np.stack([e, -c, _cross(e, -c)])


def frame_angles(direction: np.ndarray, frame: np.ndarray) -> tuple[float, float]:
    """(theta, phi) degrees of a direction in a :func:`keypoint_frame`: theta the angle toward
    the camera within the interpretation plane (0: across the image, 90: at the camera), phi
    the angle out of the plane."""
    th, ph = frame_angles_many(np.asarray(direction, dtype=np.float64)[None], frame)
    return float(th[0]), float(ph[0])


def frame_angles_many(directions: np.ndarray, frame: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`frame_angles` of (M, 3) unit directions at once: (M,) theta and (M,) phi degrees."""
    abg = directions @ frame.T
    return (np.degrees(np.arctan2(abg[:, 1], abg[:, 0])),
            np.degrees(np.arcsin(np.minimum(np.maximum(abg[:, 2], -1.0), 1.0))))  # np.clip


def _pct(x: np.ndarray, q: float) -> float:
    """The ``q`` percentile with numpy's default (linear) interpolation, by partial sort
    (np.percentile and np.median cost several times more on these small arrays)."""
    pos = q / 100.0 * (len(x) - 1)
    lo = int(np.floor(pos))
    hi = min(lo + 1, len(x) - 1)
    part = partitioned(x, (lo, hi))
    return float(part[lo] + (part[hi] - part[lo]) * (pos - lo))


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The cross product of two 3-vectors (np.cross costs ~20 us per call)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def _line(p: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Centre, unit direction (sign arbitrary) and singular values (descending) of a 3D line
    fit: the SVD of the centred points, from the eigen-decomposition of their 3x3 scatter
    matrix (the same to ~1e-15; an SVD of the (N, 3) array costs several times more)."""
    c = mean0(p)
    q = p - c
    w, v = eigh_sym(q.T @ q)
    return c, v[:, 2], np.sqrt(np.maximum(w[::-1], 0.0))


def _depth_regression(uv: np.ndarray, z: np.ndarray, e0: np.ndarray, intr: Intrinsics,
                      refine_2d: bool = True) -> tuple[np.ndarray | None, np.ndarray, float]:
    """3D direction (toward +``e0``), centre and angular sigma of a finger from its (ideal)
    pixels and depths."""
    c2 = mean0(uv)
    q2 = uv - c2
    v0 = eigh_sym(q2.T @ q2)[1][:, 1]  # the principal axis of the pixels (as vt[0] of their SVD)
    e = (v0 if v0 @ e0 >= 0 else -v0) if refine_2d else e0
    sp = q2 @ e
    keep = np.ones(len(z), bool)
    for _ in range(3):
        # least squares of z on (1, sp), in closed form (means as ndarray.mean computes them)
        xk, yk = sp[keep], z[keep]
        xm, ym = float(np.add.reduce(xk)) / len(xk), float(np.add.reduce(yk)) / len(yk)
        dx = xk - xm
        sxx = float(dx @ dx)
        slope = float(dx @ (yk - ym)) / sxx if sxx > 1e-12 else 0.0
        coef = (ym - slope * xm, slope)
        res = z - (coef[0] + coef[1] * sp)
        ares = np.abs(res)
        mad = _pct(ares[keep], 50.0) * 1.4826 + 1e-4
        new = ares <= 2.5 * mad
        if np.count_nonzero(new) < 4 or (new == keep).all():
            break
        keep = new
    z0, b = float(coef[0]), float(coef[1])
    ray0 = np.array([(c2[0] - intr.cx) / intr.fx, (c2[1] - intr.cy) / intr.fy, 1.0])  # pixel_rays(c2)
    ray_e = np.array([e[0] / intr.fx, e[1] / intr.fy, 0.0])  # d ray / d pixel along e
    dp = ray_e * z0 + ray0 * b
    nd = norm3(dp)
    if nd < 1e-12:
        return None, ray0 * z0, float(np.pi / 2)
    n = int(np.count_nonzero(keep))
    sk = sp[keep]
    dk = sk - float(np.add.reduce(sk)) / n
    sd = math.sqrt(float(np.add.reduce(dk * dk)) / n) + 1e-6  # np.std(sk), its operations
    sigma_b = math.sqrt(float((res[keep] ** 2).sum()) / max(n - 2, 1)) / (sd * math.sqrt(n))
    sigma = float(np.arctan2(norm3(ray0) * sigma_b, nd))
    return dp / nd, ray0 * z0, sigma


def keypoint_line_frame(points: np.ndarray, axes: np.ndarray, *,
                  human_center: np.ndarray | None = None, arm_point: np.ndarray | None = None,
                  noise: str | NoiseModel = "kinect", focal_px: float = 525.0,
                  min_refined_points: int = 10,
                  pixels_uv: np.ndarray | None = None, index_mcp_px: np.ndarray | None = None,
                  index_tip_px: np.ndarray | None = None,
                  intrinsics: Intrinsics | None = None,
                  finger_radius_m: float = 0.011, margin_px: float = 1.5,
                  keypoint_sigma_px: float = 3.0, min_finger_points: int = 6,
                  finger_length_m: float = 0.09, line_floor_deg: float = 3.0, distal_from: float = 0.2,
                  use_length_prior: bool = True, use_plane: bool = True, band_sigma: float = 0.0,
                  fit: str = "regression", search: str = "none", flat_ratio: float = 0.5,
                  side_on_min: float = 0.8, front_layer: bool = False,
                  depth_sigma_deg: float = 6.0, max_disagree_deg: float = 90.0,
                  distal_points: int = 600, distal_candidates: int = 40, length_sigma_scale: float = 0.5,
                  max_points: int = 1500, plane_exact: bool = False,
                  ) -> tuple[np.ndarray, list[str], np.ndarray | None, dict[str, float], np.ndarray | None]:
    """Fit the index finger between two 2D keypoints (see the module docstring).

    Args:
        points: (N, 3) metres, the hand segment (camera frame).
        axes: (3, 3) the segment's principal axes (columns), for the fallback.
        pixels_uv: (N, 2) int pixel (u, v) of each point.
        index_mcp_px, index_tip_px: (2,) pixel (u, v) of the index knuckle and fingertip.
        intrinsics: of the depth image the points came from; ``pixels_uv`` and the keypoints
            are its ideal (distortion-free) pixels, as :func:`deixis.estimate_hand_direction`
            gives them, so their rays are :func:`deixis.camera.pixel_rays` without undistortion.
        finger_radius_m: finger radius used to pick the finger's pixels.
        finger_length_m: the knuckle-tip length of the length prior.
        line_floor_deg: model-error floor of the depth line's sigma.
        distal_from: the finger's pixels start this fraction of the way from the knuckle.
        margin_px: extra pixels around the finger (keypoint noise, blur).
        keypoint_sigma_px: the detector's keypoint noise (for the interpretation plane's weight).
        min_finger_points: fewest finger points before falling back to ``distal_line``.
        max_points: a larger segment (a close hand) is fitted on an evenly strided subset of
            about this many points (speed; the mask still covers the whole segment).

    Returns:
        (mask of the finger points, notes, direction toward the tip or None, info, frame) where
        info holds ``length_px``, ``finger_points``, ``line_sigma_deg`` (the line fit's
        statistical angular sigma) and ``plane_sigma_deg``, and frame is the
        :func:`keypoint_frame` its angles are in (None when it has none: a fallback).
    """

    points_all = points

    def fallback(why: str) -> tuple[np.ndarray, list[str], np.ndarray | None, dict[str, float], None]:
        mask, notes, direction = distal_line(points_all, axes, human_center=human_center,
                                             arm_point=arm_point, noise=noise, focal_px=focal_px)
        return mask, [why, *notes], direction, {}, None

    if pixels_uv is None or index_mcp_px is None or index_tip_px is None or intrinsics is None:
        return fallback("no 2D index keypoints: distal_line")
    n_all = len(points)
    step = -(-n_all // max_points) if n_all > max_points else 1
    if step > 1:
        points, pixels_uv = points[::step], np.asarray(pixels_uv)[::step]
    fx = intrinsics.fx
    m = np.asarray(index_mcp_px, dtype=np.float64).reshape(2)
    t = np.asarray(index_tip_px, dtype=np.float64).reshape(2)
    if not all(math.isfinite(v) for v in (m[0], m[1], t[0], t[1])):
        return fallback("2D index keypoints not finite: distal_line")
    seg2 = t - m
    length = norm3(seg2)
    # distal_line as a helper here: on fewer points and candidate lines than on its own
    fast: dict[str, Any] = {"max_points": distal_points, "candidates": distal_candidates, "score_points": 400}
    uv = np.asarray(pixels_uv, dtype=np.float64)
    rel = sub_rows(uv, m)
    z_med = _pct(points[:, 2], 50.0)
    r_px = finger_radius_m * fx / max(z_med, 0.1) + margin_px + band_sigma * keypoint_sigma_px
    if length > 1e-6:
        s = rel @ seg2 / (length * length)
        perp = np.abs(rel[:, 0] * seg2[1] - rel[:, 1] * seg2[0]) / length
        ext = min(0.25, 1.5 * r_px / length)
        # the knuckle end is crowded by the palm and the curled fingers: start a little out
        near = (s >= min(distal_from, 0.5 - ext)) & (s <= 1.0 + ext) & (perp <= r_px)
    else:
        s = np.zeros(len(uv))
        near = np.hypot(rel[:, 0], rel[:, 1]) <= r_px
    # how long the finger looks against how long it would look side on (~ sin of its angle to
    # the line of sight)
    side_on = length / (finger_length_m * fx / max(z_med, 0.1))
    searched = False
    if (search == "distal" or (search == "auto" and side_on >= side_on_min)) and length > 1e-6:
        # the keypoints are a few px off on a 3-px finger: search the finger with distal_line
        # among the points of a wider band, its sign fixed by the keypoints
        wide = (s >= -0.5) & (s <= 1.0 + 2 * ext + 3 * keypoint_sigma_px / length) & \
            (perp <= r_px + 2.5 * keypoint_sigma_px)
        widx = wide.nonzero()[0]
        if widx.size >= 3 * min_finger_points:

            sub = points[widx]
            back = sub[s[widx] < 0.3]
            ref = back.mean(axis=0) if len(back) else None
            fmask, fnotes, _ = distal_line(sub, principal_axes(sub)[2], arm_point=ref, noise=noise,
                                           focal_px=focal_px, flat_ratio=flat_ratio, **fast)
            if fmask.sum() >= min_finger_points:
                near = np.zeros(len(points), bool)
                near[widx[fmask]] = True
                searched = True
    idx = near.nonzero()[0]
    if idx.size < min_finger_points:
        return fallback(f"only {idx.size} segment points along the 2D finger: distal_line")
    p = points[idx]
    # the finger is the nearest layer along its pixels: drop what lies far behind it (palm
    # seen past the finger's edge, flying pixels)
    zf = p[:, 2]
    front = zf <= _pct(zf, 10.0) + 0.11
    if not searched and length > 1e-6 and front_layer:
        # along the finger's pixels the finger is the front layer: in each 1-px slice across
        # the 2D finger keep what lies within a finger's thickness of the nearest point
        sl = np.floor(s[idx] * length).astype(np.int64)
        sl -= sl.min()
        zmin = np.full(int(sl.max()) + 1, np.inf)
        np.minimum.at(zmin, sl, zf)
        front &= zf <= zmin[sl] + 2.5 * finger_radius_m
    idx, p = idx[front], p[front]
    if idx.size < min_finger_points:
        return fallback(f"only {idx.size} finger points in front: distal_line")
    c, d, sv = _line(p)
    # one trimmed refit: drop the 20% farthest from the line
    q = p - c
    along = q @ d
    rad = norms3(q - np.outer(along, d))
    keep = rad <= _pct(rad, 80.0) + 1e-4
    if keep.sum() >= min_finger_points:
        idx, p = idx[keep], p[keep]
        c, d, sv = _line(p)
    # orient from the knuckle to the tip: along the 2D segment's parameter
    s_f = s[idx]
    q = p - c
    if length > 1e-6 and float(((s_f - mean0(s_f)) * (q @ d)).sum()) < 0:
        d = -d
    elif length <= 1e-6 and d[2] > 0:
        d = -d  # an end-on finger seen as a dot points at the camera
    n = len(p)
    cand: dict[str, np.ndarray] = {"pca": d.copy()}
    if fit == "regression" and length > 2.0 * r_px:
        # depth is the noisy coordinate, the pixels are not: the finger's image line from
        # its pixels, its depth as a straight function of the position along it (robust least
        # squares); PCA would tilt toward the viewing ray as depth noise grows
        d_reg, c, line_sigma = _depth_regression(uv[idx], p[:, 2], seg2 / length, intrinsics,
                                                 refine_2d=True)
        if d_reg is None:
            return fallback("finger depth regression failed: distal_line")
        d = d_reg
        cand["reg"] = d_reg
    else:
        resid = math.sqrt(max(float((sv[1:] ** 2).sum()) / max(n - 2, 1), 1e-12))
        line_sigma = float(np.arctan2(resid, max(float(sv[0]), 1e-6)))
    los = math.degrees(np.arccos(min(1.0, abs(float(d @ c)) / max(norm3(c), 1e-9))))
    # the line fit's own statistics, a floor for model error (a bent finger, the knuckle end),
    # growing as the finger turns end-on (depth then sees the finger's rounded front)
    line_sigma = float(np.hypot(line_sigma, math.radians(line_floor_deg)))
    line_sigma /= max(np.sin(math.radians(los)), 0.25)
    notes: list[str] = []
    # the keypoints' viewing rays (pixel_rays without undistortion: the pixels are ideal already)
    rays = np.array([[(m[0] - intrinsics.cx) / fx, (m[1] - intrinsics.cy) / intrinsics.fy, 1.0],
                     [(t[0] - intrinsics.cx) / fx, (t[1] - intrinsics.cy) / intrinsics.fy, 1.0]])
    # 3. the finger lifted with a length prior: the tip where depth sees it, the knuckle on its
    # viewing ray one finger length away (behind the tip when depth says it points at us)
    near_tip = (np.hypot(uv[idx, 0] - t[0], uv[idx, 1] - t[1]) <= r_px + 1.0).nonzero()[0]
    len_sigma = float("inf")
    if use_length_prior and near_tip.size >= 2:
        z_tip = float(mean0(np.sort(p[near_tip, 2])[: max(2, near_tip.size // 4)])) + 0.5 * finger_radius_m
        p_tip = rays[1] * z_tip
        r = rays[0]
        rr, rp, pp = float(r @ r), float(r @ p_tip), float(p_tip @ p_tip)
        disc = rp * rp - rr * (pp - finger_length_m**2)
        if disc > 0:
            z_m = (rp + math.sqrt(disc)) / rr if d[2] < 0 else (rp - math.sqrt(disc)) / rr
            d_len = p_tip - r * z_m
            d_len /= norm3(d_len)
            cand["len"] = d_len
            lateral = norm3(_cross(d_len, p_tip / norm3(p_tip)))
            cos_t = math.sqrt(max(1.0 - lateral * lateral, 1e-4))
            dl = math.sqrt(2.0) * keypoint_sigma_px * z_tip / fx / finger_length_m
            # the prior is trusted more for a finger near end-on (the case it is there for)
            len_sigma = float(np.hypot(dl / cos_t, 0.15 * lateral / cos_t)) * (1.0 if searched else length_sigma_scale)
            w_line, w_len = 1.0 / line_sigma**2, 1.0 / len_sigma**2
            d = (w_line * d + w_len * d_len * (1.0 if d_len @ d >= 0 else -1.0))
            d /= norm3(d)
            notes.append(f"length-prior weight {w_len / (w_line + w_len):.2f}")
    plane_sigma = float("inf")
    if use_plane and length > 1e-6:
        normal = _cross(rays[0], rays[1])
        nn = norm3(normal)
        if nn > 1e-12:
            normal /= nn
            plane_sigma = float(np.arctan2(math.sqrt(2.0) * keypoint_sigma_px, length))
            comb = 1.0 / math.sqrt(1.0 / line_sigma**2 + 1.0 / len_sigma**2)
            alpha = 0.0 if plane_exact else plane_sigma**2 / (plane_sigma**2 + comb**2)
            # shrink the out-of-plane part toward the plane by (1 - alpha)
            d = d - (1.0 - alpha) * float(d @ normal) * normal
            d = d / norm3(d)
            notes.append(f"interpretation plane weight {1 - alpha:.2f}")
    cand["plane"] = d.copy()
    agree = float("nan")
    if depth_sigma_deg > 0:
        # 5. the depth geometry's own line (distal_line on the whole segment), averaged in by
        # the two uncertainties; how far apart they are tells the sigma model a lot
        _, _, d_geo = distal_line(points, axes, arm_point=None if length <= 1e-6 else
                                  rays[0] * z_med, noise=noise, focal_px=focal_px,
                                  **fast)
        if d_geo is not None:
            d_geo = d_geo if d_geo @ d >= 0 else -d_geo
            agree = math.degrees(np.arccos(clip_unit(float(d_geo @ d))))
            cand["geo"] = d_geo
            comb = 1.0 / math.sqrt(1.0 / line_sigma**2 + 1.0 / len_sigma**2)
            wk, wg = 1.0 / comb**2, 1.0 / math.radians(depth_sigma_deg) ** 2
            if agree < max_disagree_deg:
                d = wk * d + wg * d_geo
                d /= norm3(d)
                notes.append(f"depth-geometry weight {wg / (wk + wg):.2f}")
    mask = np.zeros(n_all, bool)
    mask[idx * step] = True
    info = {"length_px": length, "disagree_deg": agree, "finger_points": float(n), "line_sigma_deg": math.degrees(line_sigma),
            "plane_sigma_deg": math.degrees(plane_sigma) if math.isfinite(plane_sigma) else 90.0,
            "length_sigma_deg": math.degrees(len_sigma) if math.isfinite(len_sigma) else 90.0}
    frame = keypoint_frame(m, t, intrinsics)
    if frame is not None:
        cand["final"] = d
        th, ph = frame_angles_many(np.stack(list(cand.values())), frame)
        for k, key in enumerate(cand):
            info[f"th_{key}"], info[f"ph_{key}"] = float(th[k]), float(ph[k])
        info.update(side_on=side_on, z_med_m=z_med, tip_points=float(near_tip.size),
                    segment_points=float(n_all), radius_px=r_px)
    return mask, notes, d, info, frame


def keypoint_line(points: np.ndarray, axes: np.ndarray, **params: Any,
                  ) -> tuple[np.ndarray, list[str], np.ndarray | None, dict[str, float]]:
    """Fit the index finger between two 2D keypoints: :func:`keypoint_line_frame` (its
    parameters, the module docstring) without the frame."""
    mask, notes, d, info, _ = keypoint_line_frame(points, axes, **params)
    return mask, notes, d, info


# the registry reads a method's parameters from its signature
keypoint_line.__signature__ = inspect.signature(keypoint_line_frame).replace(  # type: ignore[attr-defined]
    return_annotation=inspect.signature(keypoint_line).return_annotation)
