"""Evaluation: direction metrics, data-set runs, sensitivity sweeps, reports and plots."""

from deixis.evaluation.metrics import (
    THRESHOLDS_DEG,
    DirectionMetric,
    angular_errors,
    summarise_errors,
)
from deixis.evaluation.runner import evaluate_isl, evaluate_samples, summarise_rows

__all__ = [
    "THRESHOLDS_DEG",
    "DirectionMetric",
    "angular_errors",
    "evaluate_isl",
    "evaluate_samples",
    "summarise_errors",
    "summarise_rows",
]
