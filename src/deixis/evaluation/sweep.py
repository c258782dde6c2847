"""Parameter sensitivity of the plane sweeps, like the seed's Table VII.

Example:
    >>> rows = sweep_plane_params("synth184")  # doctest: +SKIP
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from deixis.evaluation.runner import evaluate_isl

__all__ = ["TABLE_VII_GRID", "sweep_plane_params"]

#: The seed's Table VII settings: ((N2, eps2), (N3, eps3)).
TABLE_VII_GRID: tuple[tuple[tuple[int, float], tuple[int, float]], ...] = (
    ((3, 0.5), (2, 0.5)),
    ((4, 0.33), (2, 0.5)),
    ((4, 0.33), (3, 0.33)),
)


def sweep_plane_params(folder: str | Path, grid: Sequence[tuple[tuple[int, float], tuple[int, float]]] = TABLE_VII_GRID,
                       method: str = "plane_sweep", limit: int | None = None,
                       **eval_kwargs: Any) -> list[dict[str, Any]]:
    """Evaluate ``plane_sweep`` for each ((N2, eps2), (N3, eps3)) of ``grid``.

    Returns:
        One row per setting: ``n2, eps2, n3, eps3, mean_axis_error_deg, accuracy_axis_20``
        (the seed's Table VII columns, axis-only as the seed scores) and the sign-aware ones.
    """
    rows = []
    for (n2, e2), (n3, e3) in grid:
        rep = evaluate_isl(folder, method=method, limit=limit,
                           method_params={"n2": n2, "eps2": e2, "n3": n3, "eps3": e3}, **eval_kwargs)
        rows.append({"n2": n2, "eps2": e2, "n3": n3, "eps3": e3,
                     "mean_axis_error_deg": rep["mean_axis_error_deg"],
                     "accuracy_axis_20": rep["accuracy_axis"]["20"],
                     "mean_error_deg": rep["mean_error_deg"],
                     "accuracy_20": rep["accuracy"]["20"]})
    return rows
