"""Training the ``keypoint_refined`` direction model (PyTorch, behind the ``train`` extra).

Rows come from running ``keypoint_line`` on generator frames with simulated detector
keypoints (:func:`collect_rows`); the target is the true finger axis written as
``(theta, phi)`` in the noisy keypoints' frame, minus ``keypoint_line``'s own. The model is
a one-hidden-layer tanh perceptron fitted with a Huber loss and weight decay
(:func:`fit_refine_model`); :func:`cross_validate` scores settings by group (a generator
seed: a capture, never shuffled rows).

Example:
    >>> rows = collect_rows("kinect_v1-a", seeds=[1, 2], draws=2)  # doctest: +SKIP
    >>> x, y, g, base = training_arrays(rows)  # doctest: +SKIP
    >>> model = fit_refine_model(x, y, hidden=16, weight_decay=1e-3)  # doctest: +SKIP
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from deixis.direction.keypoints import frame_angles, keypoint_frame
from deixis.direction.refine import RefineModel, apply_correction, refine_features, wrap_axis_deg

__all__ = ["axis_errors_deg", "collect_rows", "cross_validate", "fit_refine_model", "sample_factors",
           "training_arrays"]


def collect_rows(family: str, seeds: Sequence[int], draws: int = 2, count: int = 184,
                 cache: str | Path | None = None, benchmark: bool = False) -> list[dict[str, Any]]:
    """``keypoint_line`` on every frame of a family's seeds, ``draws`` keypoint-noise draws each.

    Rows: info, direction, truth, keypoints, intrinsics, seed, family, id, the sigma model's
    inputs (origin, points used, bound, notes) and the sample's factors. With ``benchmark`` the
    keypoints are drawn exactly as :func:`deixis.evaluation.evaluate_isl` draws them (one draw),
    so a model applied to these rows gives that evaluation's figures.
    """
    from deixis.estimate import _ideal_pixels, estimate_hand_direction
    from deixis.evaluation.factors import SENSOR_NOISE, simulate_detector_keypoints
    from deixis.evaluation.families import DEFAULT_CACHE, family_dataset
    from deixis.io.isl import list_isl_ids, read_isl_sample

    rows: list[dict[str, Any]] = []
    for seed in seeds:
        folder = family_dataset(family, count, seed, cache or DEFAULT_CACHE)
        for i in list_isl_ids(folder):
            s = read_isl_sample(folder, i)
            m, t = s.meta.get("index_mcp_px"), s.meta.get("index_tip_px")
            if m is None or t is None:
                continue
            factors = sample_factors(s, family)
            sensor = factors["sensor"]
            intr = s.frame.camera.intrinsics
            for k in range(draws):
                rng = np.random.default_rng([i, 2026] if benchmark else [seed, i, 100 + k])
                mm, tt = simulate_detector_keypoints(np.asarray(m, float), np.asarray(t, float), rng)
                est = estimate_hand_direction(s.frame, s.hand_box, human_box=s.person_box,
                                              noise=SENSOR_NOISE.get(sensor, "kinect"),
                                              index_mcp_px=mm, index_tip_px=tt,
                                              method="keypoint_line").estimate
                if not est.ok or est.direction is None or est.origin is None:
                    continue
                # the keypoints as the method saw them: with the lens distortion removed
                ideal = _ideal_pixels(np.stack([mm, tt]), intr)
                rows.append({"seed": seed, "family": family, "id": i, "info": dict(est.info),
                             "direction": est.direction, "truth": np.asarray(s.direction, float),
                             "mcp": ideal[0], "tip": ideal[1], "intrinsics": intr, "origin": est.origin,
                             "points_used": est.points_used, "n_points": est.n_points,
                             "bound_deg": est.bound_deg, "notes": list(est.notes), **factors})
    return rows


def sample_factors(sample: Any, family: str) -> dict[str, Any]:
    """The factors of a family's sample the evaluation tables group by (sensor, family, angle to
    the line of sight, distance band, hand form, finger-forearm angle)."""
    from deixis.evaluation.factors import forearm_bin, los_bin
    from deixis.synth.scene import distance_band

    fac = dict(sample.meta.get("factors") or {})
    los = sample.meta.get("angle_to_los_deg")
    dist = float(np.linalg.norm(sample.hand_point))
    return {"sensor": fac.get("sensor", "kinect_v1"), "family": family, "los": los_bin(los),
            "angle_to_los_deg": los, "band": sample.meta.get("band") or distance_band(dist),
            "distance_m": dist, "form": sample.meta.get("form", "unknown"),
            "forearm": forearm_bin(fac.get("finger_forearm_deg"))}


def training_arrays(rows: Sequence[dict[str, Any]]) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[Any]]:
    """(X features, Y (theta, phi) corrections in degrees, group (seed) of each row, the rows
    kept: those where ``keypoint_line`` reported its frame angles)."""
    xs, ys, gs, kept = [], [], [], []
    for r in rows:
        x = refine_features(r["info"])
        frame = keypoint_frame(r["mcp"], r["tip"], r["intrinsics"])
        if x is None or frame is None:
            continue
        truth = r["truth"] if float(r["truth"] @ r["direction"]) >= 0 else -r["truth"]
        th, ph = frame_angles(truth, frame)
        ys.append([float(wrap_axis_deg(th - r["info"]["th_final"])), ph - r["info"]["ph_final"]])
        xs.append(x)
        gs.append(r["seed"])
        kept.append(r)
    return np.array(xs), np.array(ys), np.array(gs), kept


def axis_errors_deg(rows: Sequence[dict[str, Any]], delta_deg: np.ndarray | None) -> np.ndarray:
    """Axis errors (degrees) of the rows' directions, corrected by ``delta_deg`` (M, 2) if given."""
    out = []
    for k, r in enumerate(rows):
        d = r["direction"]
        frame = keypoint_frame(r["mcp"], r["tip"], r["intrinsics"]) if delta_deg is not None else None
        if delta_deg is not None and frame is not None:
            d = apply_correction(r["info"], frame, delta_deg[k])
        out.append(np.degrees(np.arccos(min(1.0, abs(float(d @ r["truth"]))))))
    return np.array(out)


def fit_refine_model(x: np.ndarray, y: np.ndarray, *, hidden: int = 16, weight_decay: float = 1e-3,
                     huber_deg: float = 5.0, epochs: int = 1500, lr: float = 0.01, seed: int = 0,
                     meta: dict[str, Any] | None = None) -> RefineModel:
    """Fit the perceptron (full batch Adam, Huber loss on degrees, L2 on the weights)."""
    from deixis._deps import require

    torch = require("torch", "train")
    torch.manual_seed(seed)
    mean = x.mean(axis=0)
    scale = x.std(axis=0)
    scale[scale < 1e-6] = 1.0
    xt = torch.tensor((x - mean) / scale, dtype=torch.float32)
    yt = torch.tensor(y, dtype=torch.float32)
    net = torch.nn.Sequential(torch.nn.Linear(x.shape[1], hidden), torch.nn.Tanh(), torch.nn.Linear(hidden, 2))
    with torch.no_grad():
        net[2].weight.mul_(0.1)
        net[2].bias.zero_()
    opt = torch.optim.Adam(net.parameters(), lr=lr)
    loss_fn = torch.nn.HuberLoss(delta=huber_deg)
    for _ in range(epochs):
        opt.zero_grad()
        l2 = sum((p**2).sum() for n, p in net.named_parameters() if n.endswith("weight"))
        loss = loss_fn(net(xt), yt) + weight_decay * l2
        loss.backward()
        opt.step()
    w = {n: p.detach().double().numpy() for n, p in net.named_parameters()}
    return RefineModel(mean=mean, scale=scale, w1=w["0.weight"].T.copy(), b1=w["0.bias"].copy(),
                       w2=w["2.weight"].T.copy(), b2=w["2.bias"].copy(),
                       meta={"hidden": hidden, "weight_decay": weight_decay, "huber_deg": huber_deg,
                             "epochs": epochs, "rows": int(len(x)), **(meta or {})})


def cross_validate(x: np.ndarray, y: np.ndarray, groups: np.ndarray, rows: Sequence[dict[str, Any]],
                   folds: int = 4, **params: Any) -> dict[str, float]:
    """Mean axis error before and after the correction, out of fold (groups split into ``folds``)."""
    ug = np.unique(groups)
    fold_of = {g: k % folds for k, g in enumerate(ug)}
    fid = np.array([fold_of[g] for g in groups])
    pred = np.zeros_like(y)
    for k in range(folds):
        tr, te = fid != k, fid == k
        if te.any():
            pred[te] = fit_refine_model(x[tr], y[tr], **params).predict(x[te])
    base = axis_errors_deg(rows, None)
    after = axis_errors_deg(rows, np.clip(pred, -60, 60))
    return {"base_mean_deg": float(base.mean()), "mean_deg": float(after.mean()),
            "within_20": float((after <= 20).mean()), "base_within_20": float((base <= 20).mean()),
            "pred": pred, "errors": after}  # type: ignore[dict-item]
