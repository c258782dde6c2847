"""Error tables by factor (angle to the line of sight, distance band, hand form, finger-forearm
angle, sensor, family), the sigma reliability table, and simulated detector keypoints.

Example:
    >>> los_bin(22.0), forearm_bin(47.0)
    ('15-30', '40-50')
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

__all__ = [
    "FACTOR_TABLES",
    "LOS_BINS",
    "SENSOR_NOISE",
    "factor_table",
    "forearm_bin",
    "los_bin",
    "reliability",
    "simulate_detector_keypoints",
]

#: Bins of the angle between the pointing axis and the line of sight to the hand (degrees).
LOS_BINS = ((0, 15), (15, 30), (30, 45), (45, 60), (60, 75), (75, 90))
#: Bins of the finger-forearm angle (degrees); the generator draws 0-50, re-aiming a finger at
#: the camera can push a few just past 50.
FOREARM_BINS = ((0, 10), (10, 20), (20, 30), (30, 40), (40, 50), (50, 90))
#: The noise model a user would set for each generator sensor.
SENSOR_NOISE = {"kinect_v1": "kinect", "realsense_d435": "realsense_d4xx", "azure_kinect": "azure_kinect"}
#: Row keys the factor tables group by (README order).
FACTOR_TABLES = ("los", "band", "form", "forearm", "sensor", "family")


def _bin(x: float | None, bins: Sequence[tuple[int, int]]) -> str:
    if x is None or not np.isfinite(x):
        return "unknown"
    for lo, hi in bins:
        if lo <= x < hi or (hi == bins[-1][1] and x == hi):
            return f"{lo}-{hi}"
    return "unknown"


def los_bin(angle_deg: float | None) -> str:
    """The angle-to-line-of-sight bin of a sample (``"15-30"``, ...)."""
    return _bin(angle_deg, LOS_BINS)


def forearm_bin(angle_deg: float | None) -> str:
    """The finger-forearm angle bin of a sample (``"0-10"``, ...)."""
    return _bin(angle_deg, FOREARM_BINS)


def simulate_detector_keypoints(mcp_px: np.ndarray, tip_px: np.ndarray, rng: np.random.Generator,
                                sigma_px: float = 3.0, outlier_p: float = 0.05,
                                outlier_px: tuple[float, float] = (8.0, 25.0)) -> tuple[np.ndarray, np.ndarray]:
    """Ground-truth 2D keypoints as a hand-landmark detector would give them.

    Each keypoint moves by N(0, ``sigma_px``) per axis; with probability ``outlier_p`` one of the
    two (chosen at random) is instead displaced by ``outlier_px`` in a random direction.
    """
    out = [np.asarray(mcp_px, float) + rng.normal(0, sigma_px, 2),
           np.asarray(tip_px, float) + rng.normal(0, sigma_px, 2)]
    if rng.random() < outlier_p:
        k = int(rng.integers(0, 2))
        ang = rng.uniform(0, 2 * np.pi)
        out[k] = np.asarray([mcp_px, tip_px][k], float) + rng.uniform(*outlier_px) * np.array([np.cos(ang), np.sin(ang)])
    return out[0], out[1]


def _summary(err: np.ndarray, n: int) -> dict[str, Any]:
    return {
        "count": n,
        "failed": int(n - len(err)),
        "mean_axis_error_deg": float(err.mean()) if len(err) else None,
        "median_axis_error_deg": float(np.median(err)) if len(err) else None,
        "within_20": float((err <= 20).sum() / n) if n else None,
    }


def factor_table(rows: Sequence[dict[str, Any]], key: str) -> dict[str, dict[str, Any]]:
    """Axis error by the values of ``key`` (failed samples count as misses)."""
    groups: dict[str, list[dict[str, Any]]] = {}
    for r in rows:
        groups.setdefault(str(r.get(key, "unknown")), []).append(r)

    def order(k: str) -> tuple[float, str]:
        head = k.split("-")[0]
        return (float(head), k) if head.replace(".", "").isdigit() else (1e9, k)

    out = {}
    for value in sorted(groups, key=order):
        g = groups[value]
        err = np.array([r["axis_error_deg"] for r in g if r.get("axis_error_deg") is not None])
        out[value] = _summary(err, len(g))
    return out


def reliability(rows: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """How often the axis error falls within 1 and 2 predicted sigmas (ok samples with a sigma)."""
    pairs = [(r["axis_error_deg"], r["sigma_deg"]) for r in rows
             if r.get("axis_error_deg") is not None and r.get("sigma_deg") is not None]
    if not pairs:
        return {"count": 0, "within_1sigma": None, "within_2sigma": None}
    e, s = np.array(pairs).T
    unc = np.array([bool(r.get("uncertain")) for r in rows if r.get("axis_error_deg") is not None
                    and r.get("sigma_deg") is not None])
    out: dict[str, Any] = {"count": len(e), "within_1sigma": float((e <= s).mean()), "within_2sigma": float((e <= 2 * s).mean()),
           "median_sigma_deg": float(np.median(s)), "uncertain": float(unc.mean())}
    if unc.any() and (~unc).any():
        out["mean_error_trusted_deg"] = float(e[~unc].mean())
        out["mean_error_uncertain_deg"] = float(e[unc].mean())
    # by sigma quartile: does a larger sigma mean a larger error?
    qs = np.quantile(s, [0.25, 0.5, 0.75])
    idx = np.searchsorted(qs, s, side="right")
    out["by_sigma_quartile"] = [
        {"median_sigma_deg": float(np.median(s[idx == k])), "mean_error_deg": float(e[idx == k].mean()),
         "within_1sigma": float((e[idx == k] <= s[idx == k]).mean())}
        for k in range(4) if np.any(idx == k)
    ]
    return out
