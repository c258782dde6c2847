"""Training the landmark gesture classifier on real hand landmarks (numpy only).

Data: a CSV of ``label, x0, y0, ..., x20, y20`` rows (21 MediaPipe landmarks, any 2D unit), as
in ``hand-keypoints-open-fist-pointer/keypoint.csv`` (labels 0 open, 1 fist, 2 pointer). Open
hands and fists are *not pointing*, pointers are *pointing*. The seed also counts the flat hand
(fingers extended together, thumb flexed) as pointing; the data has no such class, so flat
hands are made from the open hands of each split by closing the fingers' spread onto the middle
finger and flexing the thumb into the palm (a geometric edit of real landmarks), and labelled
pointing.

The split is stratified and seeded (70 / 15 / 15); the MLP trains with Adam and stops early on
the validation loss. The result reports accuracy like the seed's Table IV.

Example:
    >>> model, report = train_landmark_classifier("keypoint.csv")  # doctest: +SKIP
"""

from __future__ import annotations

import csv
import logging
from pathlib import Path
from typing import Any

import numpy as np

from deixis.errors import InputError
from deixis.perception.gesture import MLP, hand_features

__all__ = ["close_fingers", "load_keypoint_csv", "train_landmark_classifier", "train_mlp"]

log = logging.getLogger(__name__)

POINTING_LABELS = {2}


def load_keypoint_csv(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """(N, 21, 2) landmarks and (N,) integer labels from the CSV; errors name the line."""
    p = Path(path)
    if not p.is_file():
        raise InputError(f"landmark CSV {p} does not exist or is not a file")
    rows, labels = [], []
    try:
        with p.open(newline="", encoding="utf-8") as fh:
            for lineno, row in enumerate(csv.reader(fh), start=1):
                if not row:
                    continue
                if len(row) != 43:
                    raise InputError(f"{p} line {lineno}: expected 43 values (label + 42), got {len(row)}")
                try:
                    labels.append(int(row[0]))
                    rows.append([float(v) for v in row[1:]])
                except ValueError:
                    raise InputError(f"{p} line {lineno}: values must be numbers") from None
    except UnicodeDecodeError:
        raise InputError(f"{p} is not UTF-8 text") from None
    if not rows:
        raise InputError(f"{p} holds no rows")
    lm = np.asarray(rows).reshape(-1, 21, 2)
    if not np.all(np.isfinite(lm)):
        raise InputError(f"{p}: landmarks must be finite")
    return lm, np.asarray(labels)


def close_fingers(lm: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Flat hands from open ones: fingers rotated onto the middle finger, thumb flexed.

    Args:
        lm: (N, 21, 2) open-hand landmarks.
        rng: random generator (how far each finger closes, 75-100%).
    """
    out = lm.astype(np.float64).copy()
    mid_dir = out[:, 12] - out[:, 9]
    mid_ang = np.arctan2(mid_dir[:, 1], mid_dir[:, 0])
    for base in (5, 13, 17):  # index, ring, pinky: rotate joints about the knuckle
        d = out[:, base + 3] - out[:, base]
        ang = np.arctan2(d[:, 1], d[:, 0])
        delta = np.angle(np.exp(1j * (mid_ang - ang)))
        rot = delta * rng.uniform(0.75, 1.0, len(out))
        c, s = np.cos(rot), np.sin(rot)
        for j in range(base + 1, base + 4):
            v = out[:, j] - out[:, base]
            out[:, j, 0] = out[:, base, 0] + c * v[:, 0] - s * v[:, 1]
            out[:, j, 1] = out[:, base, 1] + s * v[:, 0] + c * v[:, 1]
    palm = (out[:, 0] + out[:, 5] + out[:, 9] + out[:, 17]) / 4.0
    for j, k in ((2, 0.3), (3, 0.6), (4, 0.8)):  # thumb into the palm
        f = k * rng.uniform(0.8, 1.0, len(out))
        out[:, j] = out[:, j] * (1 - f[:, None]) + palm * f[:, None]
    return out


def train_mlp(x_tr: np.ndarray, y_tr: np.ndarray, x_va: np.ndarray, y_va: np.ndarray, *,
              hidden: int = 24, epochs: int = 300, lr: float = 3e-3, weight_decay: float = 1e-4,
              batch: int = 128, patience: int = 25, seed: int = 0) -> tuple[MLP, list[dict[str, float]]]:
    """Train a 2-layer MLP (softmax over 2 classes) with Adam; early stopping on val loss."""
    rng = np.random.default_rng(seed)
    mean = x_tr.mean(axis=0)
    std = x_tr.std(axis=0) + 1e-6
    xt = (x_tr - mean) / std
    xv = (x_va - mean) / std
    d = xt.shape[1]
    params = {
        "w1": rng.normal(0, np.sqrt(2 / d), (d, hidden)), "b1": np.zeros(hidden),
        "w2": rng.normal(0, np.sqrt(1 / hidden), (hidden, 2)), "b2": np.zeros(2),
    }
    m = {k: np.zeros_like(v) for k, v in params.items()}
    v2 = {k: np.zeros_like(v) for k, v in params.items()}

    def forward(x: np.ndarray, p: dict[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
        h = np.maximum(x @ p["w1"] + p["b1"], 0.0)
        lg = h @ p["w2"] + p["b2"]
        lg = lg - lg.max(axis=1, keepdims=True)
        e = np.exp(lg)
        return h, e / e.sum(axis=1, keepdims=True)

    def loss(x: np.ndarray, y: np.ndarray, p: dict[str, np.ndarray]) -> float:
        _, pr = forward(x, p)
        return float(-np.log(pr[np.arange(len(y)), y] + 1e-12).mean())

    best, best_params, wait, step, history = np.inf, None, 0, 0, []
    for epoch in range(epochs):
        order = rng.permutation(len(xt))
        for i in range(0, len(order), batch):
            idx = order[i : i + batch]
            xb, yb = xt[idx], y_tr[idx]
            h, pr = forward(xb, params)
            g = pr.copy()
            g[np.arange(len(yb)), yb] -= 1.0
            g /= len(yb)
            grads = {"w2": h.T @ g, "b2": g.sum(axis=0)}
            gh = (g @ params["w2"].T) * (h > 0)
            grads["w1"] = xb.T @ gh
            grads["b1"] = gh.sum(axis=0)
            step += 1
            for k in params:
                gk = grads[k] + (weight_decay * params[k] if k.startswith("w") else 0.0)
                m[k] = 0.9 * m[k] + 0.1 * gk
                v2[k] = 0.999 * v2[k] + 0.001 * gk * gk
                mh = m[k] / (1 - 0.9**step)
                vh = v2[k] / (1 - 0.999**step)
                params[k] = params[k] - lr * mh / (np.sqrt(vh) + 1e-8)
        lv = loss(xv, y_va, params)
        acc = float((forward(xv, params)[1].argmax(axis=1) == y_va).mean())
        history.append({"epoch": epoch + 1, "train_loss": loss(xt, y_tr, params), "val_loss": lv, "val_acc": acc})
        if lv < best - 1e-5:
            best, best_params, wait = lv, {k: v.copy() for k, v in params.items()}, 0
        else:
            wait += 1
            if wait >= patience:
                break
    p = best_params or params
    return MLP(mean, std, p["w1"], p["b1"], p["w2"], p["b2"]), history


def _split(labels: np.ndarray, rng: np.random.Generator, frac: tuple[float, float] = (0.7, 0.15)) -> dict[str, np.ndarray]:
    out: dict[str, list[int]] = {"train": [], "validation": [], "test": []}
    for lab in np.unique(labels):
        idx = rng.permutation(np.flatnonzero(labels == lab))
        n_tr = int(round(frac[0] * len(idx)))
        n_va = int(round(frac[1] * len(idx)))
        out["train"] += idx[:n_tr].tolist()
        out["validation"] += idx[n_tr : n_tr + n_va].tolist()
        out["test"] += idx[n_tr + n_va :].tolist()
    return {k: np.asarray(sorted(v)) for k, v in out.items()}


def train_landmark_classifier(csv_path: str | Path, *, seed: int = 0, flat_hands: bool = True,
                              **mlp_kwargs: Any) -> tuple[dict[str, Any], dict[str, Any]]:
    """Train on the CSV; returns (the model JSON to save, the report).

    The report has, per split, counts and accuracies for pointing and not-pointing hands (the
    seed's Table IV columns), on the real rows; ``flat_hands`` has the same for the flat hands
    made from that split's open hands.
    """
    lm, labels = load_keypoint_csv(csv_path)
    rng = np.random.default_rng(seed)
    splits = _split(labels, rng)
    y_all = np.isin(labels, list(POINTING_LABELS)).astype(int)
    feats = hand_features(lm)
    parts: dict[str, tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]] = {}
    for name, idx in splits.items():
        x, y = feats[idx], y_all[idx]
        open_idx = idx[labels[idx] == 0]
        if flat_hands and len(open_idx):
            xf = hand_features(close_fingers(lm[open_idx], rng))
            yf = np.ones(len(xf), int)
        else:
            xf, yf = np.zeros((0, feats.shape[1])), np.zeros(0, int)
        parts[name] = (x, y, xf, yf)
    x_tr = np.concatenate([parts["train"][0], parts["train"][2]])
    y_tr = np.concatenate([parts["train"][1], parts["train"][3]])
    x_tr = x_tr + rng.normal(0, 0.01, x_tr.shape)  # landmark jitter
    x_va = np.concatenate([parts["validation"][0], parts["validation"][2]])
    y_va = np.concatenate([parts["validation"][1], parts["validation"][3]])
    model, history = train_mlp(x_tr, y_tr, x_va, y_va, seed=seed, **mlp_kwargs)
    table: dict[str, Any] = {}
    for name, (x, y, xf, _yf) in parts.items():
        pred = model.proba(x).argmax(axis=1)
        row = {
            "pointing": int((y == 1).sum()),
            "pointing_accuracy": float((pred[y == 1] == 1).mean()) if (y == 1).any() else None,
            "non_pointing": int((y == 0).sum()),
            "non_pointing_accuracy": float((pred[y == 0] == 0).mean()) if (y == 0).any() else None,
            "total": int(len(y)),
            "accuracy": float((pred == y).mean()),
        }
        if len(xf):
            row["flat_hands"] = int(len(xf))
            row["flat_hand_accuracy"] = float((model.proba(xf).argmax(axis=1) == 1).mean())
        table[name] = row
    report = {"table": table, "epochs": len(history), "history": history[-5:],
              "data": str(csv_path), "seed": seed}
    model_json = {"kind": "deixis landmark gesture classifier", "classes": ["not_pointing", "pointing"],
                  "features": "hand_features v1", "trained_on": Path(csv_path).name, "seed": seed,
                  "table": table, "mlp": model.to_json()}
    return model_json, report
