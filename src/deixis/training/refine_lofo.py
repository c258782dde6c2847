"""Leave-one-family-out training and evaluation of ``keypoint_refined`` and its sigma model.

A *fold* holds some generator families out. Inside the training families only, the model's
setting (hidden units, weight decay) is chosen by cross-validation that leaves one training
family out at a time (:func:`family_cv`); the chosen setting's out-of-fold corrections give the
training rows the sigma models are fitted on (:func:`sigma_fits`), so the sigma sees corrections
of a model that did not train on the rows, as at run time (the blended-quantile sigma, its
width chosen leaving one inner group out; and the log-linear weights, the fallback). The model
refitted on every training row and that sigma model are then applied to the held-out families' benchmark rows
(:func:`evaluate_rows`), which no choice read.

Rows come from :func:`deixis.training.direction_refine.collect_rows` (``keypoint_line`` once
per frame and keypoint draw); applying a model to them gives what ``keypoint_refined`` with that
model returns, without running the estimator again.

Example:
    >>> fitter = FoldFitter(training_rows)  # doctest: +SKIP
    >>> train = frozenset({"kinect_v1-a", "kinect_v1-b", "azure_kinect-a"})  # doctest: +SKIP
    >>> fold = run_fold(fitter, train, [frozenset({f}) for f in train], test_rows)  # doctest: +SKIP
    >>> summarise_rows(fold["rows"])["mean_axis_error_deg"]  # doctest: +SKIP
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from deixis.direction.keypoints import keypoint_frame
from deixis.direction.refine import RefineModel, apply_correction, refine_features
from deixis.direction.sigma_model import QuantileSigma
from deixis.direction.uncertainty import (
    fit_sigma_weights,
    predict_sigma,
    quantile_inputs,
    sigma_features,
)
from deixis.training.direction_refine import axis_errors_deg, fit_refine_model, training_arrays
from deixis.training.sigma_quantile import fit_quantile_sigma

__all__ = ["GRID", "FoldFitter", "corrected", "evaluate_rows", "family_cv", "run_fold", "sigma_fits"]

#: Settings (hidden units, weight decay) the inner cross-validation chooses among.
GRID: tuple[tuple[int, float], ...] = ((64, 0.01), (128, 0.01), (128, 0.03))


class FoldFitter:
    """Models fitted on every training row of a set of families, each (families, setting) once.

    The folds share fits: the model trained without families {F, G} is the inner CV model of
    both the fold holding F out and the one holding G out, and the model trained without F is
    both fold F's model and an inner CV model of the shipped one.
    """

    def __init__(self, rows: Sequence[dict[str, Any]], epochs: int = 800) -> None:
        self.x, self.y, _, self.kept = training_arrays(rows)
        self.families = np.array([r["family"] for r in self.kept])
        self.epochs = epochs
        self._cache: dict[tuple[frozenset[str], int, float], RefineModel] = {}

    def fit(self, families: frozenset[str], hidden: int, weight_decay: float) -> RefineModel:
        key = (families, hidden, weight_decay)
        if key not in self._cache:
            sel = np.isin(self.families, sorted(families))
            if not sel.any():
                raise ValueError(f"no training rows of families {sorted(families)}")
            self._cache[key] = fit_refine_model(
                self.x[sel], self.y[sel], hidden=hidden, weight_decay=weight_decay, epochs=self.epochs,
                meta={"families": sorted(families), "seeds": sorted({int(r["seed"]) for r, s in
                                                                     zip(self.kept, sel, strict=True) if s})})
        return self._cache[key]

    def prefit(self, keys: Sequence[tuple[frozenset[str], int, float]], workers: int = 1) -> None:
        """Fit these (families, hidden, weight decay) models ahead, ``workers`` processes at a
        time (the results are those :meth:`fit` would give: each fit is seeded)."""
        todo = [k for k in dict.fromkeys(keys) if k not in self._cache]
        if workers <= 1 or len(todo) < 2:
            for k in todo:
                self.fit(*k)
            return
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor

        tasks = []
        for fams, hidden, wd in todo:
            sel = np.isin(self.families, sorted(fams))
            seeds = sorted({int(r["seed"]) for r, s in zip(self.kept, sel, strict=True) if s})
            tasks.append((self.x[sel], self.y[sel], hidden, wd, self.epochs,
                          {"families": sorted(fams), "seeds": seeds}))
        # spawned, not forked: a fork of a process with running threads (torch, a Ray client,
        # MediaPipe) can deadlock in the child
        with ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn")) as pool:
            for k, model in zip(todo, pool.map(_fit_task, tasks), strict=True):
                self._cache[k] = model


def _fit_task(task: tuple[Any, ...]) -> RefineModel:
    x, y, hidden, wd, epochs, meta = task
    return fit_refine_model(x, y, hidden=hidden, weight_decay=wd, epochs=epochs, meta=meta)


def family_cv(fitter: FoldFitter, train: frozenset[str], inner: Sequence[frozenset[str]],
              grid: Sequence[tuple[int, float]] = GRID
              ) -> tuple[tuple[int, float], np.ndarray, list[dict[str, Any]], np.ndarray]:
    """Choose a setting by cross-validation inside the ``train`` families: each group of
    ``inner`` (a family, or a sensor's families) is predicted by the model fitted on the other
    training families.

    Returns:
        (the setting with the lowest out-of-fold mean axis error, its out-of-fold corrections
        (M, 2) in degrees of the training rows, a table row per setting, the training rows' mask).
    """
    if len(inner) < 2:
        raise ValueError(f"family_cv needs two inner groups or more, got {len(inner)}")
    sel = np.isin(fitter.families, sorted(train))
    kept = [r for r, s in zip(fitter.kept, sel, strict=True) if s]
    fam = fitter.families[sel]
    table, best = [], None
    for hidden, wd in grid:
        pred = np.zeros((int(sel.sum()), 2))
        for group in inner:
            te = np.isin(fam, sorted(group))
            model = fitter.fit(train - group, hidden, wd)
            pred[te] = model.predict(fitter.x[sel][te])
        err = axis_errors_deg(kept, np.clip(pred, -60.0, 60.0))
        table.append({"hidden": hidden, "weight_decay": wd, "mean_deg": float(err.mean()),
                      "within_20": float((err <= 20).mean())})
        if best is None or err.mean() < best[0]:
            best = (float(err.mean()), (hidden, wd), pred)
    assert best is not None  # the grid is not empty
    return best[1], best[2], table, sel


def corrected(row: dict[str, Any], delta_deg: np.ndarray | None) -> tuple[np.ndarray, dict[str, Any]]:
    """A row's direction and info as ``keypoint_refined`` gives them for ``delta_deg`` (None or
    no keypoint frame: ``keypoint_line``'s answer unchanged)."""
    d, info = np.asarray(row["direction"], float), dict(row["info"])
    frame = keypoint_frame(row["mcp"], row["tip"], row["intrinsics"])
    if delta_deg is None or frame is None or "th_final" not in info:
        return d, info
    d_new = apply_correction(info, frame, np.clip(delta_deg, -60.0, 60.0))
    base = apply_correction(info, frame, np.zeros(2))  # keypoint_line's own line
    info["correction_deg"] = float(np.degrees(np.arccos(np.clip(abs(float(d_new @ base)), 0.0, 1.0))))
    if any(n.startswith("pointing part too small") for n in row["notes"]):
        # estimate_direction then drops the method's line for the whole segment's axis (the row's
        # direction), the refined one too; its info keeps the correction
        return d, info
    return d_new, info


def _sigma_inputs(row: dict[str, Any], d: np.ndarray, info: dict[str, Any]) -> dict[str, Any]:
    return {"direction": d, "origin": row["origin"], "points_used": row["points_used"],
            "n_points": row["n_points"], "bound_deg": row["bound_deg"], "notes": row["notes"], "info": info}


def _sigma_rows(kept: Sequence[dict[str, Any]], delta_deg: np.ndarray
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[int]]:
    """(sigma features, quantile-model inputs, axis errors, row indices) of the rows with the
    keypoint frame angles, corrected by ``delta_deg``."""
    feats, qx, errs, idx = [], [], [], []
    for k, (r, dl) in enumerate(zip(kept, delta_deg, strict=True)):
        d, info = corrected(r, dl)
        f = sigma_features(**_sigma_inputs(r, d, info))
        x = quantile_inputs(f, info)
        if info.get("length_px") is None or x is None:
            continue
        feats.append(f)
        qx.append(x)
        errs.append(np.degrees(np.arccos(min(1.0, abs(float(d @ r["truth"]))))))
        idx.append(k)
    return np.array(feats), np.array(qx), np.array(errs), idx


def sigma_fits(kept: Sequence[dict[str, Any]], delta_deg: np.ndarray, groups: Sequence[Any]) -> dict[str, Any]:
    """Both sigma models of ``keypoint_refined``, fitted on the rows (with keypoint information)
    corrected by out-of-fold ``delta_deg``, from one pass over them:

    - ``sigma_model``: the blended-quantile model (:mod:`deixis.training.sigma_quantile`), its
      width chosen leaving one of ``groups`` (one label per row) out at a time, ``sigma_cv`` its
      table, ``train_coverage`` the shares within 1 and 2 sigma of the out-of-group predictions
      the blend was calibrated on;
    - ``sigma_weights``: the log-linear weights (the fallback of a model file without the
      learned sigma), ``loglinear_train_coverage`` their shares on the same rows.
    """
    f, x, e, idx = _sigma_rows(kept, delta_deg)
    w = fit_sigma_weights(f, e, coverage_2sigma=0.95)
    sig = np.clip(np.exp(f @ np.asarray(w)), 0.5, 90.0)
    model, table = fit_quantile_sigma(x, e, np.asarray(groups)[idx])
    chosen = next(t for t in table if t["hidden"] == model.meta["hidden"])
    return {"sigma_model": model, "sigma_cv": table, "sigma_setting": model.meta["hidden"],
            "train_coverage": (chosen["within_1sigma"], chosen["within_2sigma"]),
            "sigma_weights": w, "loglinear_train_coverage": (float(np.mean(e <= sig)), float(np.mean(e <= 2 * sig)))}


def evaluate_rows(rows: Sequence[dict[str, Any]], model: RefineModel | None,
                  sigma_weights: Sequence[float] | None,
                  sigma_model: QuantileSigma | None = None) -> list[dict[str, Any]]:
    """Per-sample rows in :func:`deixis.evaluation.runner.summarise_rows`'s layout for the
    benchmark rows corrected by ``model`` (None: ``keypoint_line``) with ``sigma_weights`` (or
    ``sigma_model`` where it applies)."""
    out = []
    for r in rows:
        x = refine_features(r["info"])
        delta = model.predict(x) if model is not None and x is not None else None
        d, info = corrected(r, delta)
        has_kp = info.get("length_px") is not None
        p = predict_sigma("keypoint_refined" if model is not None else "keypoint_line",
                          **_sigma_inputs(r, d, info), weights=sigma_weights if has_kp else None,
                          quantile_model=sigma_model if model is not None else None)
        truth = np.asarray(r["truth"], float)
        axis = float(np.degrees(np.arccos(min(1.0, abs(float(d @ truth))))))
        signed = float(np.degrees(np.arccos(np.clip(float(d @ truth), -1.0, 1.0))))
        out.append({"id": r["id"], "direction": [float(v) for v in d], "truth": truth.tolist(),
                    "error_deg": signed, "axis_error_deg": axis, "time_ms": None,
                    "bound_deg": r["bound_deg"], "status": "ok", "reason": "",
                    "sigma_deg": p.sigma_deg, "uncertain": p.uncertain,
                    **{k: r[k] for k in ("band", "form", "los", "forearm", "sensor", "family",
                                         "distance_m", "angle_to_los_deg")}})
    return out


def run_fold(fitter: FoldFitter, train: frozenset[str], inner: Sequence[frozenset[str]],
             test_rows: Sequence[dict[str, Any]], grid: Sequence[tuple[int, float]] = GRID) -> dict[str, Any]:
    """Choose (by ``inner`` CV), fit and calibrate on the ``train`` families; evaluate on
    ``test_rows``. Returns the setting, the inner CV table, the model, the sigma weights and
    the evaluated rows."""
    setting, oof, table, sel = family_cv(fitter, train, inner, grid)
    kept = [r for r, s in zip(fitter.kept, sel, strict=True) if s]
    group_of = {f: k for k, g in enumerate(inner) for f in g}
    sig = sigma_fits(kept, oof, [group_of[r["family"]] for r in kept])
    model = fitter.fit(train, *setting)
    return {"setting": setting, "cv": table, "model": model, **sig,
            "rows": evaluate_rows(test_rows, model, sig["sigma_weights"], sig["sigma_model"]) if test_rows else []}
