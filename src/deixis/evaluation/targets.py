"""Target-level evaluation, as in the thesis' chapters 4-5: precision, recall and F1 per target
and averaged (eq. 16-18), the confusion matrix, deviation from target (eq. 19) with horizontal
and vertical components, breakdowns by condition and one-way ANOVA across conditions.

For a trial whose true target is ``i`` and prediction ``j``: a TP for ``i`` when ``j == i``,
else an FN for ``i`` and an FP for ``j`` (a missed hit, ``None``, is an FN only).

Horizontal / vertical components: in the plane of the target, *horizontal* is along the
person's left-right (the plane direction orthogonal to the person's facing, for a wall along
the wall, for a ceiling across the person), *vertical* the other in-plane direction (up-down on
a wall, toward-away from the person on a ceiling).

Example:
    >>> m = classification_metrics(["A", "A", "B"], ["A", "B", "B"])
    >>> round(m["f1_mean"], 3)
    0.667
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from deixis.targets import Plane

__all__ = ["anova", "classification_metrics", "confusion_matrix", "deviation_components", "deviation_summary"]


def confusion_matrix(true: Sequence[str], pred: Sequence[str | None],
                     labels: Sequence[str] | None = None) -> tuple[list[str], np.ndarray]:
    """(labels, counts) with rows = true, columns = predicted; a last column ``none`` for misses."""
    labs = list(labels) if labels is not None else sorted(set(true))
    cols = labs + ["none"]
    m = np.zeros((len(labs), len(cols)), dtype=np.int64)
    for t, p in zip(true, pred, strict=True):
        if t not in labs:
            continue
        j = cols.index(p) if p in labs else len(labs)
        m[labs.index(t), j] += 1
    return cols, m


def classification_metrics(true: Sequence[str], pred: Sequence[str | None],
                           labels: Sequence[str] | None = None) -> dict[str, Any]:
    """Per target precision, recall, F1 and their means (and SDs) over targets."""
    labs = list(labels) if labels is not None else sorted(set(true))
    cols, m = confusion_matrix(true, pred, labs)
    per: dict[str, dict[str, float]] = {}
    for i, lab in enumerate(labs):
        tp = float(m[i, i])
        fn = float(m[i].sum() - tp)
        fp = float(m[:, i].sum() - tp)
        prec = tp / (tp + fp) if tp + fp > 0 else 0.0
        rec = tp / (tp + fn) if tp + fn > 0 else 0.0
        f1 = 2 * prec * rec / (prec + rec) if prec + rec > 0 else 0.0
        per[lab] = {"precision": prec, "recall": rec, "f1": f1, "support": int(m[i].sum())}
    arr = {k: np.array([v[k] for v in per.values()]) for k in ("precision", "recall", "f1")}
    return {
        "per_target": per,
        "precision_mean": float(arr["precision"].mean()) if per else 0.0,
        "recall_mean": float(arr["recall"].mean()) if per else 0.0,
        "f1_mean": float(arr["f1"].mean()) if per else 0.0,
        "precision_sd": float(arr["precision"].std(ddof=1)) if len(per) > 1 else 0.0,
        "recall_sd": float(arr["recall"].std(ddof=1)) if len(per) > 1 else 0.0,
        "f1_sd": float(arr["f1"].std(ddof=1)) if len(per) > 1 else 0.0,
        "accuracy": float(np.trace(m[:, : len(labs)]) / max(m.sum(), 1)),
        "confusion": {"labels": cols, "matrix": m.tolist()},
    }


def deviation_components(hit: np.ndarray, center: np.ndarray, plane: Plane,
                         facing: np.ndarray) -> tuple[float, float, float]:
    """(total, horizontal, vertical) deviation (m) of a hit from a target centre on a plane."""
    n = plane.normal
    lateral = np.cross(np.array([0.0, 0.0, 1.0]), np.asarray(facing, float))
    h = lateral - (lateral @ n) * n
    if np.linalg.norm(h) < 1e-6:
        h = plane.axes[0]
    h = h / np.linalg.norm(h)
    v = np.cross(n, h)
    d = np.asarray(hit, float) - np.asarray(center, float)
    return float(np.linalg.norm(d)), abs(float(d @ h)), abs(float(d @ v))


def deviation_summary(total: Sequence[float], horizontal: Sequence[float], vertical: Sequence[float]) -> dict[str, float]:
    """Mean and SD of the deviation and its components (m)."""
    t, h, v = (np.asarray(x, float) for x in (total, horizontal, vertical))

    def sd(a: np.ndarray) -> float:
        return float(a.std(ddof=1)) if len(a) > 1 else 0.0

    return {"mean": float(t.mean()) if len(t) else float("nan"), "sd": sd(t),
            "horizontal_mean": float(h.mean()) if len(h) else float("nan"), "horizontal_sd": sd(h),
            "vertical_mean": float(v.mean()) if len(v) else float("nan"), "vertical_sd": sd(v),
            "count": int(len(t))}


def anova(groups: Mapping[str, Sequence[float]]) -> dict[str, Any]:
    """One-way ANOVA across condition groups (scipy): F, p and the group means."""
    from scipy.stats import f_oneway

    vals = {k: np.asarray(v, float) for k, v in groups.items() if len(v) > 1}
    out: dict[str, Any] = {"means": {k: float(v.mean()) for k, v in vals.items()},
                           "counts": {k: int(len(v)) for k, v in vals.items()}}
    if len(vals) < 2:
        out.update(F=None, p=None)
        return out
    res = f_oneway(*vals.values())
    out.update(F=float(res.statistic), p=float(res.pvalue))
    return out
