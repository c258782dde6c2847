"""Running the thesis' experiments (E1, E2) on simulated trials, for each ray model, with and
without per-user calibration.

For each trial: the frames whose elbow angle says pointing form the episode; its first and
fourth quartiles are dropped and the ray of the middle half is averaged (the thesis' rule);
the ray meets the scene; the nearest target is the prediction. Calibration: each subject's
calibration trials (at targets outside the grid) give the mean estimated hit per calibration
target, and a per-axis linear regression per plane maps estimated to true hits; it is applied to
that subject's main trials, per observation position.

Example:
    >>> result = run_experiment("e1", n_iterations=2)  # doctest: +SKIP
"""

from __future__ import annotations

import logging
import math
from collections import defaultdict
from typing import Any

import numpy as np

from deixis.calibration import fit_plane_calibration
from deixis.direction.skeleton import (
    SKELETON_MODELS,
    Ray,
    arm_is_pointing,
    fuse_rays,
    hand_ray,
    joint_sigma_m,
    orient_like,
    skeleton_ray,
)
from deixis.evaluation.targets import (
    anova,
    classification_metrics,
    deviation_components,
    deviation_summary,
)
from deixis.experiments.simulate import Layout, Trial, e1_layout, e2_layout, simulate_trials
from deixis.referencing.core import episode_ray as stabilised_ray
from deixis.targets import resolve_ray
from deixis.temporal import Episode

__all__ = ["SKELETON_MODELS", "episode_ray", "run_experiment"]

log = logging.getLogger(__name__)

FACING = np.array([1.0, 0.0, 0.0])


def episode_ray(trial: Trial, model: str, arm: str = "right", max_elbow_angle_deg: float = 30.0) -> tuple[Ray | None, str]:
    """The stabilised ray of one trial for a joint-pair model, or (None, reason)."""
    cam_pos = trial.cam2world[:3, 3]

    def sigma(p: np.ndarray) -> float:
        return joint_sigma_m(float(np.linalg.norm(p - cam_pos)))

    ep = Episode(trial.subject, arm)
    for k, joints in enumerate(trial.joints):
        pointing, _ = arm_is_pointing(joints, arm, max_elbow_angle_deg=max_elbow_angle_deg)
        if not pointing:
            continue
        r = skeleton_ray(joints, model, arm, joint_sigma=sigma)
        if r is None:
            continue
        ep.t.append(float(k))
        ep.origins.append(r.origin)
        ep.directions.append(r.direction)
        ep.extra.append({"sigma": r.sigma_rad})
    if not ep.directions:
        return None, "no frame recognised as pointing"
    return stabilised_ray(ep, model), ""


def _hand_geometry_ray(trial: Trial, seed: int) -> tuple[Ray | None, str]:
    """Render the trial's held pose once and estimate the hand's direction (first system)."""
    from deixis.camera import Camera, Intrinsics
    from deixis.estimate import estimate_hand_direction
    from deixis.synth.scene import PersonSpec, SceneSpec, render
    from deixis.synth.sensor import SensorArtefacts

    info = trial.person_spec
    cam = Camera(Intrinsics(615.0, 615.0, 319.5, 239.5, 640, 480), cam2world=trial.cam2world)
    spec = SceneSpec(camera=cam, people=(PersonSpec(0, np.zeros(2), 0.0, {info["arm"]: info["spec"]}, info["scale"]),),
                     wall_x_m=6.0, artefacts=SensorArtefacts(noise="realsense_d4xx", quantise=False),
                     noise_seed=seed)
    s = render(spec)
    if not s.truth.hands or s.truth.hand_box is None or s.truth.hands[0].visible_pixels < 20:
        return None, "the pointing hand is not visible to the camera"
    res = estimate_hand_direction(s.frame, s.truth.hand_box, human_box=s.truth.person_box)
    e = res.estimate
    if not e.ok or e.direction is None or e.origin is None:
        return None, e.reason
    return hand_ray(e.direction, e.tip if e.tip is not None else e.origin, trial.cam2world, info["arm"],
                    e.bound_deg, sigma_deg=e.sigma_deg), ""


def _rays_for(trials: list[Trial], models: list[str], hand_geometry: bool, seed: int,
              show_progress: bool = False) -> dict[str, list[tuple[Ray | None, str]]]:
    from deixis._progress import progress

    out: dict[str, list[tuple[Ray | None, str]]] = {m: [] for m in models}
    for k, tr in enumerate(progress(trials, total=len(trials), desc="trials", enabled=show_progress)):
        sk = {m: episode_ray(tr, m) for m in SKELETON_MODELS if m in models or m == "shoulder_wrist"}
        hg: tuple[Ray | None, str] = (None, "hand geometry not run")
        if hand_geometry and ("hand_geometry" in models or "fused" in models):
            hg = _hand_geometry_ray(tr, seed + k)
            if hg[0] is not None:
                # the arm tells which way the hand's axis points (the hand alone may not)
                hg = (orient_like(hg[0], sk["shoulder_wrist"][0]), "")
        for m in models:
            if m in sk:
                out[m].append(sk[m])
            elif m == "hand_geometry":
                out[m].append(hg)
            elif m == "fused":
                parts = [r for r in (hg[0], sk["shoulder_wrist"][0]) if r is not None]
                out[m].append((fuse_rays(parts, origin=hg[0].origin if hg[0] is not None else None), "")
                              if parts else (None, "no ray to fuse"))
    return out


def _evaluate_model(layout: Layout, trials: list[Trial], rays: list[tuple[Ray | None, str]]) -> dict[str, Any]:
    scene = layout.scene
    main = [i for i, t in enumerate(trials) if not t.calibration]
    # calibration: per (subject, condition, plane), mean hit per calibration target -> regression
    groups: dict[tuple[str, str, str], dict[str, list[np.ndarray]]] = defaultdict(lambda: defaultdict(list))
    for i, t in enumerate(trials):
        r = rays[i][0]
        tgt = scene.target(t.target)
        if not t.calibration or r is None or tgt.plane is None:
            continue
        res = resolve_ray(scene, r.origin, r.direction, r.sigma_rad, planes=[tgt.plane])
        if res.hit is not None and res.plane == tgt.plane:
            groups[(t.subject, t.condition, tgt.plane)][t.target].append(res.hit)
    cals = {}
    for key, per_t in groups.items():
        plane = scene.plane(key[2])
        est = np.array([plane.to_plane_coords(np.mean(v, axis=0)) for v in per_t.values()])
        tru = np.array([plane.to_plane_coords(scene.target(tid).center) for tid in per_t])
        try:
            cals[key] = fit_plane_calibration(est, tru, "per_axis")
        except Exception as exc:  # too few calibration hits: leave this group uncalibrated
            log.info("no calibration for %s: %s", key, exc)
    true_l: list[str] = []
    pred_raw: list[str | None] = []
    pred_cal: list[str | None] = []
    dev: dict[str, tuple[list[float], list[float], list[float]]] = {"raw": ([], [], []), "calibrated": ([], [], [])}
    by_cond: dict[str, dict[str, list[float]]] = defaultdict(lambda: defaultdict(list))
    rows: list[dict[str, Any]] = []
    failed = 0
    for i in main:
        t = trials[i]
        tgt = scene.target(t.target)
        true_l.append(t.target)
        r, why = rays[i]
        if r is None:
            failed += 1
            pred_raw.append(None)
            pred_cal.append(None)
            rows.append({"target": t.target, "condition": t.condition, "subject": t.subject, "reason": why})
            continue
        # as in the thesis, each task is intersected with its own plane (eq. 9-11 or 12-14)
        res = resolve_ray(scene, r.origin, r.direction, r.sigma_rad, planes=[tgt.plane] if tgt.plane else None)
        main_targets = [x for x in layout.targets if scene.target(x).plane == res.plane]
        if res.hit is None or res.plane is None or not main_targets:
            failed += 1
            pred_raw.append(None)
            pred_cal.append(None)
            continue
        plane = scene.plane(res.plane)

        def nearest(p: np.ndarray, cands: list[str] = main_targets) -> str:
            dist = [float(np.linalg.norm(p - scene.target(x).center)) for x in cands]
            return cands[int(np.argmin(dist))]

        pred_raw.append(nearest(res.hit))
        cal = cals.get((t.subject, t.condition, res.plane))
        hit_c = cal.apply_world(res.hit, plane) if cal is not None else res.hit
        pred_cal.append(nearest(hit_c))
        for kind, h in (("raw", res.hit), ("calibrated", hit_c)):
            if res.plane == tgt.plane:
                tot, hor, ver = deviation_components(h, tgt.center, plane, FACING)
            else:  # the ray hit another plane: the distance to the target in space
                tot = float(np.linalg.norm(h - tgt.center))
                hor = ver = float("nan")
            dev[kind][0].append(tot)
            if math.isfinite(hor):
                dev[kind][1].append(hor)
                dev[kind][2].append(ver)
            by_cond[kind][t.condition].append(tot)
        rows.append({"target": t.target, "condition": t.condition, "subject": t.subject,
                     "predicted": pred_raw[-1], "predicted_calibrated": pred_cal[-1],
                     "hit": res.hit.tolist(), "hit_calibrated": hit_c.tolist(), "plane": res.plane})
    raw = classification_metrics(true_l, pred_raw, layout.targets)
    calm = classification_metrics(true_l, pred_cal, layout.targets)
    conds = [trials[i].condition for i in main]
    f1_by_cond = {}
    for c in dict.fromkeys(conds):
        sel = [k for k, x in enumerate(conds) if x == c]
        f1_by_cond[c] = {
            "raw": classification_metrics([true_l[k] for k in sel], [pred_raw[k] for k in sel], layout.targets)["f1_mean"],
            "calibrated": classification_metrics([true_l[k] for k in sel], [pred_cal[k] for k in sel], layout.targets)["f1_mean"],
        }
    out: dict[str, Any] = {
        "trials": len(main), "failed": failed,
        "f1_mean": raw["f1_mean"], "precision_mean": raw["precision_mean"], "recall_mean": raw["recall_mean"],
        "f1_sd": raw["f1_sd"], "precision_sd": raw["precision_sd"], "recall_sd": raw["recall_sd"],
        "per_target": {k: {m: v[m] for m in ("precision", "recall", "f1")} for k, v in raw["per_target"].items()},
        "confusion": raw["confusion"],
        "calibrated": {"f1_mean": calm["f1_mean"], "precision_mean": calm["precision_mean"],
                       "recall_mean": calm["recall_mean"],
                       "per_target": {k: {m: v[m] for m in ("precision", "recall", "f1")}
                                      for k, v in calm["per_target"].items()}},
        "deviation_m": {k: deviation_summary(*v) for k, v in dev.items()},
        "deviation_by_condition": {k: {c: float(np.mean(v)) for c, v in d.items()} for k, d in by_cond.items()},
        "f1_by_condition": f1_by_cond,
        "per_target_deviation": _per_target_dev(rows, scene),
        "rows": rows,
    }
    return out


def _per_target_dev(rows: list[dict[str, Any]], scene: Any) -> dict[str, dict[str, dict[str, float]]]:
    out: dict[str, dict[str, dict[str, float]]] = {}
    for kind, key in (("raw", "hit"), ("calibrated", "hit_calibrated")):
        acc: dict[str, list[float]] = defaultdict(list)
        for r in rows:
            if key in r:
                acc[r["target"]].append(float(np.linalg.norm(np.array(r[key]) - scene.target(r["target"]).center)))
        out[kind] = {k: {"mean": float(np.mean(v)), "sd": float(np.std(v, ddof=1)) if len(v) > 1 else 0.0}
                     for k, v in acc.items()}
    return out


def run_experiment(name: str, *, models: list[str] | None = None, n_iterations: int | None = None,
                   seed: int = 0, hand_geometry: bool = True, conditions: list[str] | None = None,
                   noise_scale: float = 1.0, show_progress: bool = False) -> dict[str, Any]:
    """Simulate and evaluate ``e1`` or ``e2``; returns the result (``ray_models`` keyed by model).
    ``show_progress``: a progress bar over the trials on stderr (a terminal)."""
    from deixis.errors import InputError

    layouts = {"e1": e1_layout, "e2": e2_layout}
    if name not in layouts:
        raise InputError(f"experiment must be 'e1' or 'e2', got {name!r}")
    layout = layouts[name]()
    models = list(models or (*SKELETON_MODELS, "hand_geometry", "fused"))
    bad = sorted(set(models) - {*SKELETON_MODELS, "hand_geometry", "fused"})
    if bad:
        raise InputError(f"unknown ray model(s) {bad}")
    if not hand_geometry:
        models = [m for m in models if m not in ("hand_geometry", "fused")]
    n_it = n_iterations if n_iterations is not None else (15 if name == "e1" else 5)
    trials = simulate_trials(layout, n_iterations=n_it, seed=seed, conditions=conditions, noise_scale=noise_scale)
    rays = _rays_for(trials, models, hand_geometry, seed, show_progress)
    result: dict[str, Any] = {"experiment": name, "iterations": n_it, "seed": seed,
                              "conditions": {c: layout.conditions[c] for c in (conditions or layout.cameras)},
                              "targets": list(layout.targets), "ray_models": {}}
    for m in models:
        r = _evaluate_model(layout, trials, rays[m])
        if name == "e2":
            r["anova"] = _e2_anova(r, layout)
        else:
            r["anova"] = _e1_anova(r, layout)
        result["ray_models"][m] = r
    return result


def _dev(row: dict[str, Any], layout: Layout, kind: str) -> float:
    key = "hit" if kind == "raw" else "hit_calibrated"
    return float(np.linalg.norm(np.array(row[key]) - layout.scene.target(row["target"]).center))


def _e1_anova(r: dict[str, Any], layout: Layout) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for kind in ("raw", "calibrated"):
        groups: dict[str, dict[str, list[float]]] = {"plane": defaultdict(list), "location": defaultdict(list)}
        for row in r["rows"]:
            if "hit" not in row:
                continue
            tgt = layout.scene.target(row["target"])
            d = _dev(row, layout, kind)
            groups["plane"][tgt.plane or "none"].append(d)
            idx = int(row["target"][1:])
            groups["location"]["side" if idx in (1, 5) else "center"].append(d)
        out[kind] = {k: anova(v) for k, v in groups.items()}
    return out


def _e2_anova(r: dict[str, Any], layout: Layout) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for kind in ("raw", "calibrated"):
        res: dict[str, Any] = {"by_angle_at_distance": {}, "by_distance_at_angle": {}}
        devs: dict[str, list[float]] = defaultdict(list)
        for row in r["rows"]:
            if "hit" in row:
                devs[row["condition"]].append(_dev(row, layout, kind))
        for d in (2.0, 3.0, 4.0):
            res["by_angle_at_distance"][f"{int(d)}m"] = anova(
                {f"{int(c['angle_deg'])}deg": devs[n] for n, c in layout.conditions.items() if c["distance_m"] == d})
        for a in (0.0, 45.0, 90.0):
            res["by_distance_at_angle"][f"{int(a)}deg"] = anova(
                {f"{int(c['distance_m'])}m": devs[n] for n, c in layout.conditions.items() if c["angle_deg"] == a})
        out[kind] = res
    return out
