"""Depth-sensor noise models and the eigen-perturbation bounds of the seed (section III-C).

Noise models give the axial (along the viewing ray) standard deviation ``sigma(z, theta)`` in
metres for a depth ``z`` (metres) and an incidence angle ``theta`` (radians, between the viewing
ray and the surface normal):

- ``"kinect"``: the seed's eq. 6 (Nguyen, Izadi and Lovell 2012, Kinect v1):
  ``0.0012 + 0.0019 (z - 0.4)^2``, plus ``0.0001 / sqrt(z) * theta^2 / (pi/2 - theta)^2`` when
  ``theta > 60 deg``.
- ``"realsense_d4xx"``: Intel's stereo depth RMS error, ``z^2 * subpixel / (f_px * baseline)``
  (Grunnet-Jepsen et al., "Tuning depth cameras for best performance", Intel RealSense white
  paper); defaults for a D435 at 848x480: baseline 0.050 m, focal length 424 px (HFOV 90 deg),
  subpixel 0.08.
- ``"azure_kinect"``: Azure Kinect time of flight (NFOV unbinned): ``0.0012 + 0.00025 z^2``
  (about 1.5 mm at 1 m, 5 mm at 4 m, within the random error Tölgyessy et al. 2021 measured),
  rising at grazing incidence like the Kinect term (less light returns).
- ``"constant"``: a fixed sigma.

Each model also gives its *quantisation step* (``quantisation_step_m(z)``): the depth step of
the sensor's disparity resolution (Kinect v1: ``2.85e-3 z^2``, 1/8 px disparity; D4xx: 1/32 px
subpixel disparity; time of flight: none). :meth:`NoiseModel.effective_sigma` adds its
``step^2 / 12`` variance to the random noise.

Bounds (for the covariance ``Sigma'`` of a noisy segment, eigenvalues ``l1' >= l2' >= l3'``):

- Weyl: ``|l_i - l_i'| <= ||N|| = sigma*^2``;
- Davis-Kahan: ``sin angle(v1, v1') <= sigma*^2 / (l1' - l2')`` (eq. 5), reported in degrees and
  flagged *uninformative* when the ratio reaches 1 (the bound is then 90 deg).

Example:
    >>> model = get_noise_model("kinect")
    >>> round(float(model.sigma(np.array([2.0]), np.array([0.0]))[0]), 5)
    0.00606
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from deixis._numeric import norms3
from deixis.errors import InputError

__all__ = [
    "AzureKinectNoise",
    "ConstantNoise",
    "EigenBound",
    "KinectNoise",
    "NOISE_MODELS",
    "NoiseModel",
    "RealSenseD4xxNoise",
    "davis_kahan_bound",
    "get_noise_model",
    "incidence_angles",
    "sigma_star",
    "weyl_bound",
]


def _float(z_m: np.ndarray | float) -> np.ndarray:
    """``z_m`` as float32 when it is float32 (a rendered depth image), else as float64."""
    z = np.asarray(z_m)
    return z if z.dtype == np.float32 else z.astype(np.float64)


class NoiseModel:
    """Axial depth noise: ``sigma(z_m, theta_rad) -> metres`` (vectorised).

    ``monotonic = True`` says sigma is convex in z and never decreases with theta, so the
    maximum over a segment is at its nearest or farthest point and its largest theta.
    """

    name = "base"
    monotonic = False

    def sigma(self, z_m: np.ndarray, theta_rad: np.ndarray | float = 0.0) -> np.ndarray:
        raise NotImplementedError

    def quantisation_step_m(self, z_m: np.ndarray | float) -> np.ndarray:
        """Depth step (m) of the sensor's disparity resolution at depth ``z_m`` (0: none); float32
        for float32 depths, float64 otherwise."""
        return np.zeros(np.shape(np.asarray(z_m)))

    def effective_sigma(self, z_m: np.ndarray | float, theta_rad: np.ndarray | float = 0.0) -> np.ndarray:
        """Random noise and quantisation together: ``hypot(sigma, step / sqrt(12))`` (m)."""
        z = np.asarray(z_m, dtype=np.float64)
        return np.asarray(np.hypot(self.sigma(z, theta_rad), self.quantisation_step_m(z) / math.sqrt(12.0)),
                          dtype=np.float64)


@dataclass(frozen=True)
class KinectNoise(NoiseModel):
    """The seed's eq. 6 (Kinect v1, Nguyen et al. 2012)."""

    name = "kinect"
    monotonic = True
    #: incidence angles are clipped here: the model diverges at 90 deg.
    max_theta_deg: float = 85.0

    def sigma(self, z_m: np.ndarray, theta_rad: np.ndarray | float = 0.0) -> np.ndarray:
        z = np.asarray(z_m)
        if z.dtype != np.float32:
            z = z.astype(np.float64)
        out = 0.0012 + 0.0019 * (z - 0.4) ** 2
        th = np.abs(np.asarray(theta_rad, dtype=z.dtype))
        if th.shape != z.shape:
            th = np.broadcast_to(th, z.shape)
        steep = th > math.radians(60.0)
        if th.shape == z.shape and steep.all():  # all steep (as sigma_star asks): no indexing
            t = np.minimum(th, math.radians(self.max_theta_deg))
            return out + 0.0001 / np.sqrt(np.maximum(z, 1e-6)) * t**2 / (math.pi / 2 - t) ** 2  # type: ignore[no-any-return]
        if steep.any():
            t = np.minimum(th[steep], math.radians(self.max_theta_deg))
            zs = np.maximum(np.broadcast_to(z, th.shape)[steep], 1e-6)
            out = np.array(np.broadcast_to(out, th.shape), copy=True)
            out[steep] += 0.0001 / np.sqrt(zs) * t**2 / (math.pi / 2 - t) ** 2
        return out

    def quantisation_step_m(self, z_m: np.ndarray | float) -> np.ndarray:
        # 1/8 px disparity at f = 580 px, baseline 7.5 cm (Khoshelham and Elberink 2012)
        z = _float(z_m)
        return np.asarray(2.85e-3 * z * z)


@dataclass(frozen=True)
class RealSenseD4xxNoise(NoiseModel):
    """Intel D4xx stereo RMS depth error ``z^2 * subpixel / (focal_px * baseline_m)``."""

    name = "realsense_d4xx"
    monotonic = True
    baseline_m: float = 0.050
    focal_px: float = 424.0
    subpixel: float = 0.08

    def sigma(self, z_m: np.ndarray, theta_rad: np.ndarray | float = 0.0) -> np.ndarray:
        # The white paper's formula has no incidence-angle term, so theta is not used.
        z = np.asarray(z_m, dtype=np.float64)
        return z * z * self.subpixel / (self.focal_px * self.baseline_m)

    def quantisation_step_m(self, z_m: np.ndarray | float) -> np.ndarray:
        # the D4xx reports disparity in 1/32 px steps
        z = _float(z_m)
        return np.asarray((1.0 / (32.0 * self.focal_px * self.baseline_m)) * z * z)


@dataclass(frozen=True)
class AzureKinectNoise(NoiseModel):
    """Azure Kinect time of flight (NFOV): ``a + b z^2``, more at grazing incidence."""

    name = "azure_kinect"
    monotonic = True
    a_m: float = 0.0012
    b_per_m: float = 0.00025
    max_theta_deg: float = 85.0

    def sigma(self, z_m: np.ndarray, theta_rad: np.ndarray | float = 0.0) -> np.ndarray:
        z = np.asarray(z_m, dtype=np.float64)
        th = np.minimum(np.abs(np.asarray(theta_rad, dtype=np.float64)), math.radians(self.max_theta_deg))
        # the return falls with cos(theta); the noise grows as 1/sqrt(signal)
        return (self.a_m + self.b_per_m * z * z) / np.sqrt(np.maximum(np.cos(th), 0.1))


@dataclass(frozen=True)
class ConstantNoise(NoiseModel):
    """The same sigma everywhere."""

    name = "constant"
    monotonic = True
    sigma_m: float = 0.005

    def sigma(self, z_m: np.ndarray, theta_rad: np.ndarray | float = 0.0) -> np.ndarray:
        return np.full(np.shape(np.asarray(z_m)), float(self.sigma_m))


NOISE_MODELS: dict[str, Callable[[], NoiseModel]] = {
    "kinect": KinectNoise,
    "realsense_d4xx": RealSenseD4xxNoise,
    "azure_kinect": AzureKinectNoise,
    "constant": ConstantNoise,
}


def get_noise_model(model: str | NoiseModel) -> NoiseModel:
    """A noise model by name (``kinect``, ``realsense_d4xx``, ``azure_kinect``, ``constant``) or as given."""
    if isinstance(model, NoiseModel):
        return model
    try:
        return NOISE_MODELS[model]()
    except (KeyError, TypeError):
        raise InputError(
            f"unknown noise model {model!r}; expected one of {sorted(NOISE_MODELS)} or a NoiseModel"
        ) from None


def incidence_angles(points_cam: np.ndarray, normal: np.ndarray) -> np.ndarray:
    """Angle (radians, 0..pi/2) between each point's viewing ray and a surface normal.

    Args:
        points_cam: (N, 3) metres, camera frame.
        normal: (3,) surface normal (sign does not matter).
    """
    p = np.asarray(points_cam, dtype=np.float64)
    n = np.asarray(normal, dtype=np.float64)
    n = n / max(float(np.linalg.norm(n)), 1e-12)
    rays = p / np.maximum(np.linalg.norm(p, axis=1, keepdims=True), 1e-12)
    return np.asarray(np.arccos(np.clip(np.abs(rays @ n), 0.0, 1.0)), dtype=np.float64)


def sigma_star(points_cam: np.ndarray, model: str | NoiseModel = "kinect",
               normal: np.ndarray | None = None) -> float:
    """The upper bound ``sigma*`` (metres) of the axial noise over a segment.

    The incidence angle of each point is taken against ``normal`` (the hand's normal, e.g. the
    smallest eigenvector of its covariance); without one, 0.
    """
    p = np.asarray(points_cam, dtype=np.float64)
    if p.shape[0] == 0:
        return float("nan")
    m = get_noise_model(model)
    if m.monotonic:
        # convex in z around its minimum and increasing in theta: the worst case is at an end
        zs = np.array([float(p[:, 2].min()), float(p[:, 2].max())])
        th = 0.0
        if normal is not None:
            n = np.asarray(normal, dtype=np.float64)
            n = n / max(float(np.sqrt(n @ n)), 1e-12)  # np.linalg.norm, without its wrapper
            cos = np.abs(p @ n) / np.maximum(norms3(p), 1e-12)
            th = float(np.arccos(min(float(cos.min()), 1.0)))
        return float(m.sigma(zs, np.array([th, th])).max())
    theta = incidence_angles(p, normal) if normal is not None else np.zeros(p.shape[0])
    return float(np.max(m.sigma(p[:, 2], theta)))


def weyl_bound(sigma_star_m: float) -> float:
    """Weyl: the largest change of any eigenvalue, ``||N|| = sigma*^2`` (m^2)."""
    return float(sigma_star_m) ** 2


@dataclass(frozen=True)
class EigenBound:
    """The Davis-Kahan bound on the principal axis.

    Attributes:
        bound_deg: upper bound on the angle between the noisy and true principal eigenvectors;
            with ``n_points`` it includes the finite-sample term (see
            :func:`davis_kahan_bound`), otherwise it is the seed's eq. 5.
        bound_seed_deg: the seed's eq. 5 alone, ``asin(sigma*^2 / gap)``.
        ratio: the sine bound before clipping to 1 (of ``bound_deg``).
        eigengap_m2: ``l1' - l2'``.
        weyl_m2: Weyl's eigenvalue bound on the perturbation norm used.
        informative: False when ``bound_deg`` is 90 deg (ratio >= 1) or the gap vanishes.
    """

    bound_deg: float
    bound_seed_deg: float
    ratio: float
    eigengap_m2: float
    weyl_m2: float
    informative: bool


def _asin_deg(ratio: float) -> float:
    return 90.0 if not np.isfinite(ratio) or ratio >= 1.0 else math.degrees(math.asin(ratio))


def davis_kahan_bound(eigenvalues: np.ndarray, sigma_star_m: float,
                      n_points: int | None = None, sampling_k: float = 3.0) -> EigenBound:
    """Eq. 5 of the seed, ``sin angle(v1, v1') <= ||N|| / (l1' - l2')``, in degrees.

    The seed takes ``||N|| = sigma*^2``: the expected noise covariance. A finite segment's
    sample covariance also carries the cross term ``(1/n) sum(x_i e_i^T + e_i x_i^T)``, whose
    norm is about ``2 sigma sqrt(l1 / n)``; when noise is small against the hand's extent it
    dominates and eq. 5 is violated (measured in ``tests/test_noise.py``: it holds in 14% of
    trials at 1 mm noise, 96% at 5 mm). With ``n_points`` the bound uses
    ``||N|| = sigma*^2 + sampling_k * 2 sigma* sqrt(l1' / n)`` (``sampling_k = 3``: a
    three-sigma allowance), which held in every trial measured.

    Args:
        eigenvalues: (3,) eigenvalues of the noisy covariance, descending, m^2.
        sigma_star_m: upper bound of the noise sigma, metres.
        n_points: points the covariance was computed from (enables the finite-sample term).
        sampling_k: how many standard deviations of the cross term to allow.

    Example:
        >>> b = davis_kahan_bound(np.array([4e-3, 1e-4, 1e-5]), 0.006)
        >>> round(b.bound_deg, 2), b.informative
        (0.53, True)
    """
    lam = np.asarray(eigenvalues, dtype=np.float64)
    if lam.shape != (3,):
        raise InputError(f"eigenvalues must have shape (3,), got {lam.shape}")
    if not np.isfinite(sigma_star_m) or sigma_star_m < 0:
        raise InputError(f"sigma_star_m must be a finite number >= 0, got {sigma_star_m!r}")
    weyl = weyl_bound(sigma_star_m)
    norm = weyl
    if n_points is not None:
        if n_points < 1:
            raise InputError(f"n_points must be >= 1, got {n_points}")
        norm = weyl + sampling_k * 2.0 * sigma_star_m * math.sqrt(max(lam[0], 0.0) / n_points)
    gap = float(lam[0] - lam[1])
    if gap <= 0:
        return EigenBound(90.0, 90.0, float("inf"), gap, norm, False)
    ratio = norm / gap
    bound = _asin_deg(ratio)
    return EigenBound(bound, _asin_deg(weyl / gap), ratio, gap, norm, ratio < 1.0)
