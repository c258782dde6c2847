"""Direction metrics: angular error (sign-aware and axis-only), accuracy at thresholds, the
seed's per-threshold mean error (Tables V and VI), breakdowns by group.

The seed's reference implementation scores ``acos(|v_hat . v|)``: a reversed direction counts as
correct. deixis reports both: ``error_deg`` (sign-aware, ``acos(v_hat . v)``, 0..180) and
``axis_error_deg`` (axis-only, ``acos(|v_hat . v|)``, 0..90).

Accuracy at ``tau`` is the fraction of *all* samples (failed ones count as misses) whose error is
at most ``tau``. The seed's "mean error at tau" (Table VI(a): 6.73 / 8.82 / 10.57 deg at
10 / 15 / 20 deg) is the mean error of the samples within ``tau``.

Example:
    >>> m = DirectionMetric()
    >>> m.update(np.array([[1.0, 0, 0]]), np.array([[0.0, 1, 0]]), groups={"band": ["far"]})
    >>> m.compute()["mean_axis_error_deg"]
    90.0
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

__all__ = ["THRESHOLDS_DEG", "DirectionMetric", "angular_errors", "summarise_errors"]

THRESHOLDS_DEG = (10, 15, 20)


def angular_errors(estimated: np.ndarray, truth: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Sign-aware and axis-only angles (degrees) between rows of two (N, 3) arrays.

    Rows of ``estimated`` that are NaN give NaN errors.
    """
    e = np.asarray(estimated, dtype=np.float64).reshape(-1, 3)
    t = np.asarray(truth, dtype=np.float64).reshape(-1, 3)
    en = e / np.linalg.norm(e, axis=1, keepdims=True)
    tn = t / np.linalg.norm(t, axis=1, keepdims=True)
    c = np.clip(np.einsum("ij,ij->i", en, tn), -1.0, 1.0)
    return np.degrees(np.arccos(c)), np.degrees(np.arccos(np.abs(c)))


def summarise_errors(errors_deg: Sequence[float], n_total: int | None = None,
                     thresholds: Sequence[int] = THRESHOLDS_DEG) -> dict[str, Any]:
    """Mean, median, accuracy at each threshold and mean error within each threshold.

    Args:
        errors_deg: errors of the samples that have an estimate.
        n_total: all samples including failed ones (accuracy denominator); default ``len``.
    """
    e = np.asarray(errors_deg, dtype=np.float64)
    n = len(e) if n_total is None else int(n_total)
    out: dict[str, Any] = {
        "count": n,
        "estimated": len(e),
        "mean_deg": float(e.mean()) if len(e) else None,
        "median_deg": float(np.median(e)) if len(e) else None,
        "accuracy": {str(t): (float((e <= t).sum() / n) if n else None) for t in thresholds},
        "mean_within_deg": {str(t): (float(e[e <= t].mean()) if np.any(e <= t) else None)
                            for t in thresholds},
    }
    return out


class DirectionMetric:
    """Accumulates direction errors: ``update()`` per batch, ``compute()``, ``reset()``."""

    def __init__(self, thresholds: Sequence[int] = THRESHOLDS_DEG) -> None:
        self.thresholds = tuple(thresholds)
        self.reset()

    def reset(self) -> None:
        self._signed: list[float] = []
        self._axis: list[float] = []
        self._ok: list[bool] = []
        self._groups: dict[str, list[str]] = {}

    def update(self, estimated: np.ndarray, truth: np.ndarray,
               groups: dict[str, Sequence[str]] | None = None) -> None:
        """Add samples; a NaN row in ``estimated`` is a failed sample.

        Args:
            estimated: (N, 3) directions (NaN rows for failures).
            truth: (N, 3) ground-truth directions.
            groups: per-sample group labels by name, e.g. ``{"band": [...], "form": [...]}``.
        """
        est = np.asarray(estimated, dtype=np.float64).reshape(-1, 3)
        signed, axis = angular_errors(np.nan_to_num(est, nan=1.0), truth)
        ok = np.all(np.isfinite(est), axis=1)
        self._signed.extend(np.where(ok, signed, np.nan).tolist())
        self._axis.extend(np.where(ok, axis, np.nan).tolist())
        self._ok.extend(ok.tolist())
        for name, labels in (groups or {}).items():
            if len(labels) != len(est):
                raise ValueError(f"group {name!r} has {len(labels)} labels for {len(est)} samples")
            self._groups.setdefault(name, []).extend(str(x) for x in labels)

    def compute(self) -> dict[str, Any]:
        """The summary: overall (both error kinds) and per group value (axis-only)."""
        ok = np.asarray(self._ok, bool)
        signed = np.asarray(self._signed)
        axis = np.asarray(self._axis)
        n = len(ok)
        s_sum = summarise_errors(signed[ok], n, self.thresholds)
        a_sum = summarise_errors(axis[ok], n, self.thresholds)
        out: dict[str, Any] = {
            "count": n,
            "failed": int(n - ok.sum()),
            "mean_error_deg": s_sum["mean_deg"],
            "mean_axis_error_deg": a_sum["mean_deg"],
            "median_error_deg": s_sum["median_deg"],
            "median_axis_error_deg": a_sum["median_deg"],
            "accuracy": s_sum["accuracy"],
            "accuracy_axis": a_sum["accuracy"],
            "mean_error_within_deg": s_sum["mean_within_deg"],
            "mean_axis_error_within_deg": a_sum["mean_within_deg"],
        }
        for name, labels in self._groups.items():
            lab = np.asarray(labels)
            per: dict[str, Any] = {}
            for value in dict.fromkeys(labels):
                sel = lab == value
                a = summarise_errors(axis[sel & ok], int(sel.sum()), self.thresholds)
                s = summarise_errors(signed[sel & ok], int(sel.sum()), self.thresholds)
                per[value] = {
                    "count": int(sel.sum()),
                    "failed": int((sel & ~ok).sum()),
                    "mean_axis_error_deg": a["mean_deg"],
                    "mean_error_deg": s["mean_deg"],
                    "accuracy_axis": a["accuracy"],
                    "accuracy": s["accuracy"],
                }
            out[f"per_{name}"] = per
        return out
