"""A predicted angular error for every direction estimate, and when not to trust one.

``sigma_deg`` is the radius the axis error stays within in about 68% of cases (and, if the
error's tail behaves, within ``2 * sigma_deg`` in about 95%). It is a log-linear model of
features every estimate has:

    log(sigma_deg) = w . [1, log(points used), log(hand depth), |cos(angle to line of sight)|,
                          log(Davis-Kahan bound + 0.1), flat-hand fallback,
                          log(2D finger length px + 1), log(line-fit sigma + 0.1), no keypoints,
                          log(angle between keypoint and depth-geometry lines + 1),
                          log(the learned refinement's correction + 1)]

with one weight vector per method (:data:`SIGMA_WEIGHTS`), fitted by least squares of the log
error on the *tuning* family only (``kinect_v1-a`` of :mod:`deixis.synth.variation`, the
benchmark's seed and the development seed 1 pooled; the fit is
``fit_sigma_weights``, run by ``benchmarks/bench_accuracy.py --fit-sigma``) — except for
``keypoint_refined`` — then spread (its non-constant weights scaled) and shifted so 68% of that
family's errors fall within 1 sigma and about 95% within 2 (chosen over the plain shift by
cross-validation by capture inside the tuning family). The reliability tables of the README
check it on the held-out families.

``keypoint_refined`` takes its sigma from a learned model instead
(:mod:`deixis.direction.sigma_model`, passed as ``quantile_model``): two quantiles of the error
predicted from these features and the refinement's inputs, blended, fitted with the refinement
on all six families' training seeds, on out-of-fold corrections
(``benchmarks/train_direction_refine.py``). No spread of one log-linear score put 95% of its
errors within 2 sigma with 68% within 1 (about 91% did); its log-linear weights stay in
:data:`SIGMA_WEIGHTS` for a model file without the learned sigma.

An estimate is ``uncertain`` when the finger is near end-on (estimated axis within 15 deg of
the line of sight: depth sees a blob), when fewer than 15 points carry the axis, or when
``sigma_deg`` exceeds 25 deg.

Example:
    >>> p = predict_sigma("pca", direction=np.array([1.0, 0, 0]), origin=np.array([0, 0, 1.0]),
    ...                   points_used=800, n_points=800, bound_deg=3.0, notes=[], info={})
    >>> p.sigma_deg > 0, p.uncertain
    (True, False)
"""

from __future__ import annotations

import math
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from deixis._numeric import norm3
from deixis.direction.refine import refine_features
from deixis.direction.sigma_model import QuantileSigma

__all__ = ["SIGMA_WEIGHTS", "SigmaPrediction", "fit_sigma_weights", "predict_sigma", "quantile_inputs",
           "sigma_features"]

#: Below this angle to the line of sight a finger is near end-on (``uncertain``).
END_ON_DEG = 15.0
#: Fewest points carrying the axis for a trusted estimate.
MIN_TRUSTED_POINTS = 15
#: Above this sigma an estimate is ``uncertain``.
MAX_TRUSTED_SIGMA_DEG = 25.0

#: Fitted weights per method (see the module docstring); a method without weights gets
#: ``_GENERIC`` (a constant 10 deg).
SIGMA_WEIGHTS: dict[str, tuple[float, ...]] = {
    # nice -n 10 python benchmarks/train_direction_refine.py (all six families, seeds 1-3,
    # fitted on the leave-one-family-out corrections of the shipped model's setting: no row's
    # correction came from a model that trained on it)
    "keypoint_refined": (-0.2830, 0.0766, 0.1824, -0.1780, 0.1824, 0.0000, -0.1036, 0.1811, 0.0000, 0.4038, 0.2463),
    # python benchmarks/bench_accuracy.py --fit-sigma (kinect_v1-a, 184 frames each of seeds
    # 20261214 and 1, pooled)
    "keypoint_line": (-0.0256, 0.0722, 0.1451, 0.3712, 0.1278, 0.0000, 0.1255, 0.0256, 0.0000, 0.3706, 0.0000),
    "distal_line": (2.8936, -0.1095, -0.6502, -0.2129, 0.2667, 0.8630, 0.0000, 0.0000, 0.0000, 0.0000, 0.0000),
    "pca": (4.6133, -0.2157, -1.1460, -0.4690, 0.3439, 0.0000, 0.0000, 0.0000, 0.0000, 0.0000, 0.0000),
    "plane_sweep": (2.9315, 0.0041, -0.5531, -0.2710, 0.2844, 0.0000, 0.0000, 0.0000, 0.0000, 0.0000, 0.0000),
    "plane_sweep_ref": (3.4693, -0.0866, -0.6846, -0.3361, 0.2581, 0.0000, 0.0000, 0.0000, 0.0000, 0.0000, 0.0000),
}
_GENERIC = (float(np.log(10.0)),) + (0.0,) * 10


@dataclass(frozen=True)
class SigmaPrediction:
    sigma_deg: float
    uncertain: bool
    reasons: tuple[str, ...]
    angle_to_los_deg: float


def _los_angle(direction: np.ndarray, origin: np.ndarray) -> float:
    o = np.asarray(origin, dtype=np.float64)
    no = norm3(o)
    if no < 1e-9:
        return 90.0
    c = abs(float(np.asarray(direction, dtype=np.float64) @ o)) / no
    return float(np.degrees(np.arccos(min(c, 1.0))))


def _finite_or_zero(x: float) -> float:
    """``np.nan_to_num(x, nan=0.0)`` of a float."""
    if x != x:
        return 0.0
    return x if abs(x) != float("inf") else math.copysign(sys.float_info.max, x)


def sigma_features(*, direction: np.ndarray, origin: np.ndarray, points_used: int, n_points: int,
                   bound_deg: float | None, notes: Sequence[str], info: dict[str, Any]) -> np.ndarray:
    """The feature vector of the sigma model (see the module docstring)."""
    return _features(_los_angle(direction, origin), origin, points_used, bound_deg, notes, info)


def _features(los: float, origin: np.ndarray, points_used: int, bound_deg: float | None,
              notes: Sequence[str], info: dict[str, Any]) -> np.ndarray:
    z = max(norm3(np.asarray(origin, dtype=np.float64)), 0.1)
    flat = any(n.startswith("flat hand") for n in notes)
    has_kp = info.get("length_px") is not None
    return np.array([
        1.0,
        np.log(max(points_used, 1)),
        np.log(z),
        abs(np.cos(np.radians(los))),
        np.log(min(bound_deg if bound_deg is not None else 90.0, 90.0) + 0.1),
        float(flat),
        np.log(float(info.get("length_px", 0.0)) + 1.0),
        np.log(float(info.get("line_sigma_deg", 0.0)) + 0.1),
        0.0 if has_kp else 1.0,
        np.log(_finite_or_zero(float(info.get("disagree_deg", 0.0))) + 1.0),
        np.log(float(info.get("correction_deg", 0.0)) + 1.0),
    ])


def quantile_inputs(features: np.ndarray, info: dict[str, Any]) -> np.ndarray | None:
    """The blended-quantile sigma model's inputs: the sigma features and the refinement's
    inputs (None without ``keypoint_line``'s frame angles)."""
    x = refine_features(info)
    return None if x is None else np.concatenate((features, x))


def predict_sigma(method: str, *, direction: np.ndarray, origin: np.ndarray, points_used: int,
                  n_points: int, bound_deg: float | None, notes: Sequence[str],
                  info: dict[str, Any], weights: Sequence[float] | None = None,
                  quantile_model: QuantileSigma | None = None) -> SigmaPrediction:
    """``sigma_deg`` and the ``uncertain`` flag of one estimate (``weights`` instead of the
    method's :data:`SIGMA_WEIGHTS`, e.g. those fitted inside a cross-validation fold; a
    ``quantile_model`` (:mod:`deixis.direction.sigma_model`) instead of log-linear weights for
    ``keypoint_refined`` where the keypoint frame angles exist)."""
    los = _los_angle(direction, origin)
    f = _features(los, origin, points_used, bound_deg, notes, info)
    if method in ("keypoint_line", "keypoint_refined") and info.get("length_px") is None:
        method = "distal_line"  # it fell back to distal_line
    x = quantile_inputs(f, info) if method == "keypoint_refined" else None
    if quantile_model is not None and x is not None:
        sigma = float(quantile_model.sigma_deg(x))
    else:
        w = np.asarray(SIGMA_WEIGHTS.get(method, _GENERIC) if weights is None else weights, dtype=np.float64)
        sigma = float(np.exp(float(f @ w)))
        sigma = min(max(sigma, 0.5), 90.0) if sigma == sigma else sigma  # np.clip (NaN stays NaN)
    reasons = []
    if los < END_ON_DEG:
        reasons.append(f"near end-on finger ({los:.0f} deg from the line of sight)")
    if points_used < MIN_TRUSTED_POINTS:
        reasons.append(f"too few finger points ({points_used})")
    if sigma > MAX_TRUSTED_SIGMA_DEG:
        reasons.append(f"sigma {sigma:.0f} deg")
    return SigmaPrediction(sigma, bool(reasons), tuple(reasons), los)


def fit_sigma_weights(features: np.ndarray, errors_deg: np.ndarray, coverage: float = 0.68,
                      ridge: float = 1e-3, coverage_2sigma: float | None = None) -> tuple[float, ...]:
    """Least-squares weights of ``log(error)`` on ``features`` (M, 11), then the intercept
    shifted so that ``coverage`` of the errors fall within the predicted sigma; with
    ``coverage_2sigma`` the weights are also scaled so that share falls within 2 sigma."""
    x = np.asarray(features, dtype=np.float64)
    y = np.log(np.maximum(np.asarray(errors_deg, dtype=np.float64), 0.05))
    # constant columns (e.g. "no keypoints" for a method that never has them) get no weight
    active = np.r_[True, np.ptp(x[:, 1:], axis=0) > 1e-9]
    xa = x[:, active]
    reg = ridge * np.eye(xa.shape[1])
    reg[0, 0] = 0.0
    wa = np.linalg.solve(xa.T @ xa + reg * len(y), xa.T @ y)
    w = np.zeros(x.shape[1])
    w[active] = wa
    if coverage_2sigma is None:
        w[0] += float(np.quantile(y - x @ w, coverage))
        return tuple(float(v) for v in w)
    # spread the predicted sigmas by a power (scale the non-constant weights) so that, with the
    # intercept shifted to ``coverage`` within 1 sigma, ``coverage_2sigma`` fall within 2
    best: tuple[float, np.ndarray] | None = None
    for gamma in np.linspace(0.5, 2.5, 41):
        wg = w * gamma
        wg[0] = 0.0
        wg[0] = float(np.quantile(y - x @ wg, coverage))
        cov2 = float(np.mean(y <= x @ wg + np.log(2.0)))
        if best is None or abs(cov2 - coverage_2sigma) < best[0]:
            best = (abs(cov2 - coverage_2sigma), wg)
    assert best is not None  # the loop runs 41 times
    return tuple(float(v) for v in best[1])
