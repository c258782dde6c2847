"""The result record of a direction estimate."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["DirectionEstimate"]


@dataclass(frozen=True, eq=False)
class DirectionEstimate:
    """A 3D pointing direction from a hand segment, or the reason there is none.

    All vectors are in the frame of the input points (the camera frame unless lifted).

    Attributes:
        status: ``"ok"`` or ``"failed"``.
        reason: why it failed (empty when ok); notes on fallbacks otherwise go in ``notes``.
        direction: (3,) unit vector, pointing end first; None on failure.
        origin: (3,) metres, a point on the pointing axis (centroid of the pointing part).
        tip: (3,) metres, the extreme point of the pointing part along ``direction``.
        points_used: points the final axis was fitted to.
        n_points: points in the segment.
        eigenvalues: (3,) descending, of the covariance the direction came from (m^2).
        eigenvalues_segment: (3,) descending, of the whole segment's covariance (m^2).
        sign_resolved: True when an arm or human reference fixed the sign.
        sign_source: ``"keypoints"``, ``"arm"``, ``"human"``, ``"thin_end"`` or ``"none"``.
        bound_deg: Davis-Kahan bound on the axis error from sensor noise, degrees, with the
            finite-sample term (see :func:`deixis.noise.davis_kahan_bound`).
        bound_seed_deg: the seed's eq. 5 alone (``asin(sigma*^2 / eigengap)``), degrees.
        bound_informative: False when the bound is 90 deg (eigengap too small for the noise).
        sigma_star_m: the noise upper bound used for the bound, metres.
        method: the method's name.
        time_ms: time spent in the estimate, milliseconds.
        notes: fallbacks taken (e.g. the refined set was too small).
        sigma_deg: predicted angular error, degrees: the error is within ``sigma_deg`` in about
            68% of cases and within ``2 * sigma_deg`` in about 95% (calibrated on held-out
            generator families, see :mod:`deixis.direction.uncertainty`); None on failure.
        uncertain: True when the estimate should not be trusted (``uncertain_reasons`` says
            why: a near end-on finger, too few finger points, a large sigma).
        angle_to_los_deg: angle between the estimated axis and the line of sight to the hand.
        info: the method's diagnostics (e.g. ``length_px`` of the 2D finger).
    """

    status: str
    reason: str = ""
    direction: np.ndarray | None = None
    origin: np.ndarray | None = None
    tip: np.ndarray | None = None
    points_used: int = 0
    n_points: int = 0
    eigenvalues: np.ndarray | None = None
    eigenvalues_segment: np.ndarray | None = None
    sign_resolved: bool = False
    sign_source: str = "none"
    bound_deg: float | None = None
    bound_seed_deg: float | None = None
    bound_informative: bool = False
    sigma_star_m: float | None = None
    method: str = ""
    time_ms: float = 0.0
    notes: tuple[str, ...] = field(default_factory=tuple)
    sigma_deg: float | None = None
    uncertain: bool = True
    uncertain_reasons: tuple[str, ...] = field(default_factory=tuple)
    angle_to_los_deg: float | None = None
    info: dict[str, float] = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        return self.status == "ok"

