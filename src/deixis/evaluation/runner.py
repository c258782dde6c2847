"""Evaluating direction estimation on a data set, sample by sample.

A sample that cannot be read, or whose estimate fails, is recorded with its reason and counted;
the run goes on.

Example:
    >>> report = evaluate_isl("synth184", method="plane_sweep")  # doctest: +SKIP
    >>> report["mean_axis_error_deg"], report["accuracy_axis"]["20"]  # doctest: +SKIP
"""

from __future__ import annotations

import logging
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from deixis._progress import progress as progress_bar
from deixis.camera import Camera
from deixis.direction.result import DirectionEstimate
from deixis.errors import DeixisError
from deixis.estimate import estimate_hand_direction
from deixis.evaluation.factors import (
    FACTOR_TABLES,
    SENSOR_NOISE,
    factor_table,
    forearm_bin,
    los_bin,
    reliability,
    simulate_detector_keypoints,
)
from deixis.evaluation.metrics import DirectionMetric, angular_errors
from deixis.io.isl import list_isl_ids, read_isl_sample
from deixis.synth.scene import BANDS, distance_band

__all__ = ["KEYPOINT_MODES", "evaluate_isl", "evaluate_samples"]

#: Where 2D index keypoints come from in an evaluation: ``noisy`` (the ground truth of a
#: deixis-written set with simulated detector noise: 3 px Gaussian, 5% outliers of 8-25 px),
#: ``truth`` (exact), ``none`` (depth only).
KEYPOINT_MODES = ("noisy", "truth", "none")

log = logging.getLogger(__name__)


def _sample_row(sample_id: int, status: str, reason: str, **kw: Any) -> dict[str, Any]:
    row = {"id": sample_id, "direction": None, "error_deg": None, "axis_error_deg": None,
           "time_ms": None, "bound_deg": None, "status": status, "reason": reason}
    row.update(kw)
    return row


def _detected_boxes(detector: Any, s: Any) -> tuple[Any, Any, str]:
    """The detected hand box that best overlaps the annotated one, and its person's box."""
    from deixis.perception import associate

    det = associate(detector.detect(s.frame.color))
    best, best_iou = None, 0.0
    for h in det.hands:
        iou = h.box.iou(s.hand_box)
        if iou > best_iou:
            best, best_iou = h, iou
    if best is None or best_iou < 0.1:
        return None, None, f"the detector found no hand at the annotated box ({len(det.hands)} hand(s) found)"
    person = det.people[best.person].box if best.person is not None else None
    return best.box, person, ""


def _factors(s: Any) -> dict[str, Any]:
    f = dict(s.meta.get("factors") or {})
    los = s.meta.get("angle_to_los_deg")
    return {"angle_to_los_deg": los, "los": los_bin(los),
            "finger_forearm_deg": f.get("finger_forearm_deg"), "forearm": forearm_bin(f.get("finger_forearm_deg")),
            "sensor": f.get("sensor", "unknown"), "family": f.get("family", "unknown")}


def _keypoints(s: Any, mode: str, sample_id: int) -> dict[str, Any]:
    m, t = s.meta.get("index_mcp_px"), s.meta.get("index_tip_px")
    if mode == "none" or m is None or t is None:
        return {}
    if mode == "truth":
        return {"index_mcp_px": np.asarray(m, float), "index_tip_px": np.asarray(t, float)}
    mm, tt = simulate_detector_keypoints(np.asarray(m, float), np.asarray(t, float),
                                         np.random.default_rng([sample_id, 2026]))
    return {"index_mcp_px": mm, "index_tip_px": tt}


def evaluate_samples(folder: str | Path, ids: Sequence[int], *, method: str | None = None,
                     camera: Camera | str | Path | None = None,
                     method_params: dict[str, Any] | None = None,
                     show_progress: bool = False, detector: Any = None,
                     keypoints: str = "noisy") -> list[dict[str, Any]]:
    """Per-sample rows for the given sample ids of an isl folder (the unit of work that an
    engine can split across processes or a cluster).

    With ``detector`` the hand (and person) boxes come from it instead of the annotation: the
    detected hand that overlaps the annotated box most is evaluated; none is a failure.
    ``keypoints`` (see :data:`KEYPOINT_MODES`) says where 2D index keypoints come from; a set
    without them in ``meta/`` (the seed's own) is evaluated on depth alone. Without a
    ``noise`` parameter the noise model follows the sample's sensor when ``meta/`` names it.
    """
    if keypoints not in KEYPOINT_MODES:
        raise DeixisError(f"keypoints must be one of {KEYPOINT_MODES}, got {keypoints!r}")
    rows: list[dict[str, Any]] = []
    params = dict(method_params or {})
    for i in progress_bar(ids, total=len(ids), desc="eval", enabled=show_progress):
        try:
            s = read_isl_sample(folder, i, camera)
        except (DeixisError, ValueError, OSError) as exc:
            rows.append(_sample_row(i, "failed", f"unreadable: {exc}", band="unknown", form="unknown",
                                    truth=None))
            continue
        band = s.meta.get("band") or distance_band(float(np.linalg.norm(s.hand_point)))
        form = s.meta.get("form", "unknown")
        fac = _factors(s)
        kp = _keypoints(s, keypoints, i) if detector is None else {}
        sample_params = dict(params)
        if "noise" not in sample_params and fac["sensor"] in SENSOR_NOISE:
            sample_params["noise"] = SENSOR_NOISE[fac["sensor"]]
        hand_box, person_box = s.hand_box, s.person_box
        if detector is not None:
            hand_box, person_box, why = _detected_boxes(detector, s)
            if hand_box is None:
                rows.append(_sample_row(i, "failed", why, band=band, form=form, truth=s.direction.tolist()))
                continue
        try:
            res = estimate_hand_direction(s.frame, hand_box, human_box=person_box,
                                          method=method, **kp, **sample_params)
        except (DeixisError, ValueError) as exc:
            rows.append(_sample_row(i, "failed", f"bad sample: {exc}", band=band, form=form,
                                    truth=s.direction.tolist(), **fac))
            continue
        est = res.estimate
        if not est.ok or est.direction is None or est.bound_deg is None:
            rows.append(_sample_row(i, "failed", est.reason, band=band, form=form,
                                    truth=s.direction.tolist(), time_ms=res.timing_ms["total"], **fac))
            continue
        signed, axis = angular_errors(est.direction[None], s.direction[None])
        rows.append(_sample_row(
            i, "ok", "", band=band, form=form, truth=s.direction.tolist(), **fac,
            sigma_deg=est.sigma_deg, uncertain=est.uncertain, points_used=est.points_used,
            estimate_features=_features(est),
            direction=[float(x) for x in est.direction], error_deg=float(signed[0]),
            axis_error_deg=float(axis[0]), time_ms=float(res.timing_ms["total"]),
            bound_deg=float(est.bound_deg), sign_resolved=est.sign_resolved,
            distance_m=float(np.linalg.norm(s.hand_point)),
        ))
    return rows


def _features(est: DirectionEstimate) -> list[float]:
    from deixis.direction.uncertainty import sigma_features

    if est.direction is None or est.origin is None:  # a failed estimate has no features
        return []
    return [float(x) for x in sigma_features(direction=est.direction, origin=est.origin, points_used=est.points_used,
                          n_points=est.n_points, bound_deg=est.bound_deg, notes=est.notes,
                          info=est.info)]


def summarise_rows(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """The report (the ``deixis eval --json`` keys) from per-sample rows."""
    metric = DirectionMetric()
    est = np.array([r["direction"] if r["direction"] is not None else [np.nan] * 3 for r in rows],
                   dtype=np.float64).reshape(-1, 3)
    truth = np.array([r["truth"] if r.get("truth") is not None else [1.0, 0.0, 0.0] for r in rows],
                     dtype=np.float64).reshape(-1, 3)
    metric.update(est, truth, groups={"band": [r["band"] for r in rows],
                                      "form": [r["form"] for r in rows]})
    out = metric.compute()
    per_band = out.pop("per_band", {})
    out["per_band"] = {b: per_band.get(b, {"count": 0, "failed": 0, "mean_axis_error_deg": None,
                                           "mean_error_deg": None, "accuracy_axis": None,
                                           "accuracy": None})
                       for b in BANDS}
    for extra in set(per_band) - set(BANDS):
        out["per_band"][extra] = per_band[extra]
    times = np.array([r["time_ms"] for r in rows if r["time_ms"] is not None])
    out["timing_ms"] = {"median": float(np.median(times)) if times.size else None,
                        "p90": float(np.percentile(times, 90)) if times.size else None}
    out["failures"] = {r["id"]: r["reason"] for r in rows if r["status"] != "ok"}
    out["by_factor"] = {k: factor_table(rows, k) for k in FACTOR_TABLES
                        if any(r.get(k, "unknown") != "unknown" for r in rows)}
    out["reliability"] = reliability(rows)
    out["samples"] = [{k: r[k] for k in ("id", "direction", "error_deg", "axis_error_deg",
                                         "time_ms", "bound_deg", "status", "reason", "band", "form")}
                      | {k: r.get(k) for k in ("distance_m", "sigma_deg", "uncertain", "angle_to_los_deg",
                                               "finger_forearm_deg", "sensor", "family")} for r in rows]
    return out


def _eval_chunk(task: tuple[Any, ...]) -> list[dict[str, Any]]:
    folder, ids, method, camera, params, keypoints = task
    return evaluate_samples(folder, ids, method=method, camera=camera, method_params=params,
                            keypoints=keypoints)


def evaluate_isl(folder: str | Path, *, method: str | None = None,
                 camera: Camera | str | Path | None = None,
                 method_params: dict[str, Any] | None = None, limit: int | None = None,
                 show_progress: bool = False, detector: Any = None, engine: str | None = None,
                 workers: int | None = None, address: str | None = None,
                 keypoints: str = "noisy") -> dict[str, Any]:
    """Evaluate a direction method on an isl data set with its ground-truth hand boxes.

    Args:
        folder: the data set.
        method: direction method name (default: the library default).
        camera: camera override (else ``camera.json`` in the folder, else the seed's camera).
        method_params: parameters for the method (e.g. ``{"n2": 3, "eps2": 0.5}``).
        limit: evaluate only the first ``limit`` samples.
        show_progress: a progress bar on stderr.
        detector: take hand and person boxes from this detector instead of the annotation.
        engine: ``local`` or ``ray``: split the samples into chunks run in parallel (results
            are identical to a serial run); None runs here.
        workers, address: see :func:`deixis.batch.map_tasks`.
        keypoints: where 2D index keypoints come from (:data:`KEYPOINT_MODES`).

    Returns:
        The report: ``count``, ``failed``, errors, accuracies, ``per_band``, ``per_form``,
        ``by_factor`` (angle to the line of sight, finger-forearm angle, sensor, family, when
        the set's ``meta/`` has them), ``reliability`` (errors within 1 and 2 predicted
        sigmas), ``timing_ms``, ``samples`` (see :mod:`deixis.evaluation.metrics`) and ``rows``
        (the per-sample records, with the sigma model's features).

    Raises:
        InputError: an unknown method, or a parameter the method does not take (before any
            sample runs).
    """
    from deixis.direction.registry import check_method_params

    # the stage's own options are not the method's; anything else must be a method parameter
    own = {"score", "sign", "noise", "threshold_m", "min_points"}
    check_method_params(method, {k: v for k, v in (method_params or {}).items() if k not in own})
    ids = list_isl_ids(folder)
    if limit is not None:
        ids = ids[:limit]
    if engine is not None and detector is None:
        from deixis.batch.engine import map_tasks

        n_chunks = max(1, min(len(ids), 4 * (workers or 2)))
        chunks = [ids[k::n_chunks] for k in range(n_chunks)]
        out = map_tasks(_eval_chunk, [(str(folder), c, method, camera, method_params, keypoints) for c in chunks],
                        engine=engine, workers=workers, address=address)
        by_id = {}
        for (rows_c, why), c in zip(out, chunks, strict=True):
            if rows_c is None:
                rows_c = [_sample_row(i, "failed", f"task failed: {why}", band="unknown", form="unknown", truth=None)
                          for i in c]
            by_id.update({r["id"]: r for r in rows_c})
        rows = [by_id[i] for i in ids]
    else:
        rows = evaluate_samples(folder, ids, method=method, camera=camera, method_params=method_params,
                                show_progress=show_progress, detector=detector, keypoints=keypoints)
    report = summarise_rows(rows)
    from deixis.direction.registry import DEFAULT_METHOD

    report["method"] = method or DEFAULT_METHOD
    report["method_params"] = dict(method_params or {})
    report["dataset"] = str(folder)
    report["keypoints"] = keypoints if detector is None else "none"
    report["rows"] = rows
    report["boxes"] = "truth" if detector is None else f"detector:{getattr(detector, 'name', 'custom')}"
    return report
