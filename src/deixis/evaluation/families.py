"""Leave-families-out evaluation on the wide-randomised generator.

Every hand-made choice (the default method, its parameters, the sigma weights of the methods
without a learned part) is made on the tuning families
(:data:`deixis.synth.variation.TUNING_FAMILIES`, ``kinect_v1-a``); their figures are pooled
over the held-out ones (every other sensor x person variant). The default's learned refinement
is trained on every family (other seeds): its held-out figure comes from leaving one family out
of its training (:mod:`deixis.training.refine_lofo`). Each family
is a data set in the seed's layout written once to a cache folder (``/tmp`` by default, never
the repository) and read back like any user data set.

Example:
    >>> rep = evaluate_families(["realsense_d435-b"], count=24)  # doctest: +SKIP
    >>> rep["pooled"]["mean_axis_error_deg"]  # doctest: +SKIP
"""

from __future__ import annotations

import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from deixis.evaluation.runner import evaluate_isl, summarise_rows
from deixis.io.isl import list_isl_ids
from deixis.synth.dataset import write_synth_dataset
from deixis.synth.variation import FAMILIES, HELD_OUT_FAMILIES, TUNING_FAMILIES

__all__ = ["DEFAULT_CACHE", "evaluate_families", "family_dataset", "near_camera"]

#: Rendered families are cached by family, seed and count; the suffix is bumped whenever the
#: generator changes what it renders (v2: the D435's missing depth on thin structures).
DEFAULT_CACHE = Path(tempfile.gettempdir()) / "deixis-families-v2"


def family_dataset(family: str, count: int, seed: int, cache: str | Path = DEFAULT_CACHE) -> Path:
    """The folder of a family's data set, rendered on first use (deterministic in ``seed``)."""
    folder = Path(cache) / f"{family}-seed{seed}-n{count}"
    try:
        if len(list_isl_ids(folder)) == count:
            return folder
    except Exception:  # noqa: BLE001 - absent or partial: render it again
        pass
    write_synth_dataset(folder, count, seed, family=family, overwrite=True)
    return folder


def near_camera(rows: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """Mean axis error and share within 20 deg of the samples pointing 15-30 deg off the camera."""
    sel = [r for r in rows if r.get("los") == "15-30"]
    err = [r["axis_error_deg"] for r in sel if r.get("axis_error_deg") is not None]
    return {"count": len(sel), "mean_axis_error_deg": sum(err) / len(err) if err else None,
            "within_20": sum(e <= 20 for e in err) / len(sel) if sel else None}


def evaluate_families(families: Sequence[str] | None = None, *, count: int = 184, seed: int = 20261214,
                      method: str | None = None, method_params: dict[str, Any] | None = None,
                      keypoints: str = "noisy", cache: str | Path = DEFAULT_CACHE) -> dict[str, Any]:
    """Evaluate one method on each family and pool the held-out ones.

    Returns:
        ``{"families": {name: report}, "pooled": report over the held-out families given,
        "tuning": report over the tuning families given (or None), "held_out": [...],
        "near_camera": {...}}``; each report as :func:`deixis.evaluation.evaluate_isl`'s.
    """
    names = list(families or FAMILIES)
    reports: dict[str, dict[str, Any]] = {}
    for fam in names:
        folder = family_dataset(fam, count, seed, cache)
        reports[fam] = evaluate_isl(folder, method=method, method_params=method_params, keypoints=keypoints)
    held = [f for f in names if f in HELD_OUT_FAMILIES]
    tune = [f for f in names if f in TUNING_FAMILIES]
    held_rows = [r for f in held for r in reports[f]["rows"]]
    tune_rows = [r for f in tune for r in reports[f]["rows"]]
    return {
        "families": reports,
        "held_out": held,
        "tuning_families": tune,
        "pooled": summarise_rows(held_rows) if held_rows else None,
        "pooled_rows": held_rows,
        "tuning": summarise_rows(tune_rows) if tune_rows else None,
        "tuning_rows": tune_rows,
        "near_camera": near_camera(held_rows),
    }
