"""Pointing direction from the 3D hand segment (the seed's section III-B), and alternatives.

Methods, selectable by name through :func:`estimate_direction`:

- ``"plane_sweep"`` (the paper): eigen-decompose the hand's covariance; place ``n2`` equidistant
  planes orthogonal to ``v2`` from one outermost hand point to the other (separation ``delta``),
  count the points closer than ``eps2 * delta`` to each, keep the fullest plane's points ``H2``;
  the same with ``n3`` planes orthogonal to ``v3`` gives ``H3``; the direction is the principal
  eigenvector of ``H2 & H3``. Defaults ``n2=4, eps2=0.33, n3=3, eps3=0.33`` (Table VII).
- ``"plane_sweep_ref"`` (the public reference implementation, ``seg_process.cpp``): planes
  orthogonal to the *smallest* eigenvector first, then, inside the selected slab, planes
  orthogonal to the middle one; only the interior planes of ``n`` divisions are tried (so
  ``n - 1`` planes, separation ``range / n``, neighbourhood ``separation / k``); when fewer than
  ``min_refined_points`` remain it retries, alternately with one plane fewer and a smaller
  divisor ``k`` (i.e. a *wider* neighbourhood), until one plane is left.
- ``"pca"``: the principal eigenvector of the whole segment (the baseline).
- ``"distal_line"`` is in :mod:`deixis.direction.distal`, ``"keypoint_line"`` (2D index
  keypoints lifted with depth, ``distal_line`` without them) in
  :mod:`deixis.direction.keypoints`, and ``"keypoint_refined"`` (the default:
  ``keypoint_line`` corrected by a small learned model) in :mod:`deixis.direction.refine`
  (registered here by name).

The sign: the end of the axis away from the human is the pointing end (seed: compare with the
vector from the human centre to the hand centre). Without a human the *thin end* rule is used
(the end of the hand whose cross-section is narrower - the finger - is the pointing end) and
the result says ``sign_resolved=False``.

Example:
    >>> rng = np.random.default_rng(0)
    >>> t = rng.uniform(0, 0.08, 400)
    >>> finger = np.c_[t, rng.normal(0, 0.006, 400), 1.0 + rng.normal(0, 0.006, 400)]
    >>> fist = np.c_[rng.uniform(-0.05, 0, 800), rng.uniform(-0.04, 0.04, 800),
    ...              1.0 + rng.uniform(-0.03, 0.03, 800)]
    >>> est = estimate_direction(np.r_[finger, fist], human_center=np.array([-0.4, 0.3, 1.2]))
    >>> est.ok, bool(est.direction[0] > 0.9)
    (True, True)
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from deixis._numeric import norm3
from deixis.camera import Intrinsics
from deixis.direction.axes import (
    mean_and_eigenvalues,
    orient_direction,
    pca_axis,
    principal_axes,
    thin_end_sign,
)
from deixis.direction.plane_sweep import plane_sweep_paper, plane_sweep_reference
from deixis.direction.refine import MODEL_PATH, load_model
from deixis.direction.registry import (
    DEFAULT_METHOD,
    DIRECTION_METHODS,
    MethodFn,
    check_method_params,
    context_for,
    register_method,
)
from deixis.direction.result import DirectionEstimate
from deixis.direction.uncertainty import predict_sigma
from deixis.errors import InputError
from deixis.noise import NoiseModel, davis_kahan_bound, sigma_star

__all__ = [
    "DIRECTION_METHODS",
    "DirectionEstimate",
    "MIN_SEGMENT_POINTS",
    "estimate_direction",
    "orient_direction",
    "pca_axis",
    "plane_sweep_paper",
    "plane_sweep_reference",
    "principal_axes",
    "register_method",
    "thin_end_sign",
]

#: Fewest points a segment needs before any direction is attempted.
MIN_SEGMENT_POINTS = 10
#: A covariance whose two largest eigenvalues are this close (relative gap) has no axis.
MIN_RELATIVE_EIGENGAP = 0.05


def estimate_direction(
    points_cam: np.ndarray,
    *,
    method: str | MethodFn | None = None,
    human_center: np.ndarray | None = None,
    arm_point: np.ndarray | None = None,
    noise: str | NoiseModel = "kinect",
    sigma_star_m: float | None = None,
    min_points: int = MIN_SEGMENT_POINTS,
    min_refined_points: int = 10,
    focal_px: float = 525.0,
    pixels_uv: np.ndarray | None = None,
    index_mcp_px: np.ndarray | tuple[float, float] | None = None,
    index_tip_px: np.ndarray | tuple[float, float] | None = None,
    intrinsics: Intrinsics | None = None,
    **params: Any,
) -> DirectionEstimate:
    """Estimate the 3D pointing direction of a hand segment.

    Args:
        points_cam: (N, 3) float metres, the hand segment (camera frame or any frame).
        method: a name from :data:`DIRECTION_METHODS` or a callable
            ``fn(points, axes, **params) -> (mask, notes)``; default ``distal_line`` (chosen
            by measurement, see the README).
        human_center: (3,) metres in the same frame, the human reference for the sign.
        arm_point: (3,) a point on the arm side of the hand (wrist, or where the arm leaves the
            hand box); preferred over the human for the sign when given.
        noise: noise model (name or instance) for ``sigma*`` when ``sigma_star_m`` is None.
        sigma_star_m: fixed noise upper bound (the seed uses 0.0335 m over its whole range).
        min_points: fewest segment points accepted.
        min_refined_points: fewest points of the pointing part before falling back to the
            whole segment's axis.
        focal_px: the camera's focal length in pixels (lateral noise of ``distal_line``).
        pixels_uv: (N, 2) int pixel (u, v) of each point (``keypoint_line``).
        index_mcp_px, index_tip_px: (2,) pixel (u, v) of the index knuckle and fingertip from a
            hand-landmark detector (MediaPipe landmarks 5 and 8); ``keypoint_line`` uses them.
        intrinsics: of the depth image, whose ideal pixels ``pixels_uv`` are (``keypoint_line``).
        **params: method parameters (``n2, eps2, n3, eps3`` for ``plane_sweep``; ``n_first,
            div_first, n_second, div_second`` for ``plane_sweep_ref``; see
            :func:`deixis.direction.registry.method_parameters`). An unknown one raises.

    Returns:
        A :class:`DirectionEstimate`; degenerate input gives ``status="failed"`` and a reason.

    Raises:
        InputError: ``points_cam`` not (N, 3) or not finite; an unknown method name or
            parameter.
    """
    t0 = time.perf_counter()
    p = np.asarray(points_cam, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 3:
        raise InputError(f"points_cam must have shape (N, 3), got {p.shape}")
    if not np.isfinite(p).all():
        raise InputError("points_cam must be finite; found NaN or inf")
    if callable(method):
        fn, name = method, getattr(method, "__name__", "custom")
    else:
        name = method or DEFAULT_METHOD
        if name not in DIRECTION_METHODS:
            raise InputError(
                f"unknown direction method {name!r}; expected one of {sorted(DIRECTION_METHODS)}"
            )
        fn = DIRECTION_METHODS[name]
    check_method_params(fn if callable(method) else name, params)

    def failed(reason: str, **kw: Any) -> DirectionEstimate:
        return DirectionEstimate(status="failed", reason=reason, n_points=len(p), method=name,
                                 time_ms=(time.perf_counter() - t0) * 1e3, **kw)

    if len(p) < min_points:
        return failed(f"too few points in the segment: {len(p)} < {min_points}")
    mean, lam, axes = principal_axes(p)
    if lam[0] <= 1e-12:
        return failed("all segment points coincide (zero covariance)", eigenvalues_segment=lam)
    if (lam[0] - lam[1]) / lam[0] < MIN_RELATIVE_EIGENGAP:
        return failed(
            f"no dominant axis: the two largest eigenvalues are within "
            f"{100 * MIN_RELATIVE_EIGENGAP:.0f}% ({lam[0]:.3g}, {lam[1]:.3g} m^2)",
            eigenvalues_segment=lam,
        )
    context = {"min_refined_points": min_refined_points, "human_center": human_center,
               "arm_point": arm_point, "noise": noise, "focal_px": focal_px, "pixels_uv": pixels_uv,
               "index_mcp_px": index_mcp_px, "index_tip_px": index_tip_px, "intrinsics": intrinsics}
    out = fn(p, axes, **context_for(fn, context), **params)
    mask, notes = out[0], list(out[1])
    method_direction = out[2] if len(out) > 2 else None
    info = dict(out[3]) if len(out) > 3 else {}
    if isinstance(mask, np.ndarray) and mask.dtype == bool and mask.shape == (len(p),):
        n_part = int(np.count_nonzero(mask))
        whole = n_part == len(p)  # the whole segment: its axes are known already
        part = p if whole else p[mask]
    else:  # a custom method's index array
        part = p[mask]
        n_part, whole = len(part), False
    if n_part < max(min_refined_points, 3):
        notes.append(f"pointing part too small ({len(part)} points); used the whole segment")
        part, whole = p, True
        method_direction = None
    if whole:
        pmean, plam, paxes = mean, lam, axes
    elif method_direction is None:
        pmean, plam, paxes = principal_axes(part)
    else:  # the method's own line: the part's axes are not used, only its mean and spread
        pmean, plam = mean_and_eigenvalues(part)
        paxes = axes
    if method_direction is None and (
        plam[0] <= 1e-12 or (plam[0] - plam[1]) / plam[0] < MIN_RELATIVE_EIGENGAP
    ):
        notes.append("pointing part has no dominant axis; used the whole segment")
        part, pmean, plam, paxes = p, mean, lam, axes
    if method_direction is None:
        direction, resolved, source = orient_direction(paxes[:, 0], mean, human_center, p, arm_point)
    elif info.get("length_px") is not None:
        # the 2D keypoints give the sign (knuckle -> tip)
        direction = np.asarray(method_direction, dtype=np.float64)
        direction = direction / norm3(direction)
        resolved, source = True, "keypoints"
    else:
        # the method oriented its own line; report how the coarse axis' sign was decided
        direction = np.asarray(method_direction, dtype=np.float64)
        direction = direction / norm3(direction)
        _, resolved, source = orient_direction(axes[:, 0], mean, human_center, p, arm_point)
    bad = [k for k, v in (("direction", direction), ("origin", pmean)) if not np.isfinite(v).all()]
    if bad:  # no output holds NaN: a method's non-finite line is a failure with a reason
        return failed(f"the estimate's {' and '.join(bad)} is not finite (check the camera's focal "
                      f"length and the depth units)", eigenvalues_segment=lam)
    tip_t = (part - pmean) @ direction
    tip = part[int(np.argmax(tip_t))].copy()  # not a view into the caller's points
    s_star = sigma_star_m if sigma_star_m is not None else sigma_star(part, noise, axes[:, 2])
    bound = davis_kahan_bound(plam, s_star, n_points=len(part))
    # the learned sigma of the refinement's model file (read once it refined this estimate)
    refined = name == "keypoint_refined" and "correction_deg" in info
    qmodel = load_model(params.get("model") or MODEL_PATH).sigma if refined else None
    sig = predict_sigma(name, direction=direction, origin=pmean, points_used=len(part),
                        n_points=len(p), bound_deg=bound.bound_deg, notes=notes, info=info,
                        quantile_model=qmodel)
    return DirectionEstimate(
        status="ok",
        direction=direction,
        origin=pmean,
        tip=tip,
        points_used=len(part),
        n_points=len(p),
        eigenvalues=plam,
        eigenvalues_segment=lam,
        sign_resolved=resolved,
        sign_source=source,
        bound_deg=bound.bound_deg,
        bound_seed_deg=bound.bound_seed_deg,
        bound_informative=bound.informative,
        sigma_star_m=s_star,
        method=name,
        time_ms=(time.perf_counter() - t0) * 1e3,
        notes=tuple(notes),
        sigma_deg=sig.sigma_deg,
        uncertain=sig.uncertain,
        uncertain_reasons=sig.reasons,
        angle_to_los_deg=sig.angle_to_los_deg,
        info=info,
    )
