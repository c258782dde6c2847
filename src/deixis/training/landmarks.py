"""Training the landmark gesture classifier on real hand landmarks (torch, the ``train`` extra).

Data: a CSV of ``label, x0, y0, ..., x20, y20`` rows (21 MediaPipe landmarks, any 2D unit) in
capture order, as in ``hand-keypoints-open-fist-pointer/keypoint.csv`` (labels 0 open, 1 fist,
2 pointer). Open hands and fists are *not pointing*, pointers are *pointing*.

**Split by capture.** Neighbouring rows are consecutive video frames of one hand, so rows are
never shuffled into splits: per class, the rows in capture order are cut into contiguous blocks
(by default the first 70% train, the next 15% validation, the last 15% test), and the
``gap`` training rows next to a validation or test block are dropped, so no side holds a
neighbour of a frame of another side. Early stopping watches the validation block.

**The other shapes.** The common shapes the data lack (victory, rock, L, OK, flat hand, ...)
are built per split from that split's real rows (:mod:`deixis.training.hand_edits`), with
the ``"train"`` edit ranges for training and validation and the ``"test"`` ones for the test
block. Two unclear shapes (a half-curled index, a half-closed hand) are trained towards a
probability of 0.5, so that unclear hands fall in the classifier's abstain band. Copies of the
real training rows (``tilt_copies``) are squeezed along a random axis by cos of up to
``tilt_deg`` (a hand turned out of the image plane) and jittered; the edited shapes are turned
by up to ``shape_tilt_deg``.

**The model.** Five two-layer MLPs (:data:`RECIPE` ``members``), each on its own draw of edits
and jitter, trained with torch's Adam on soft targets (:func:`deixis.training.mlp.train_mlp`,
deterministic) and early-stopped on the validation block; their probabilities are averaged, and
averaged again over the hand and four views of it squeezed by cos ``tta_squeeze_deg`` (test-time
augmentation, :func:`deixis.perception.gesture.pointing_probability`; the classifier reads the
angle from the model's recipe). The weights are stored as plain numbers in the model JSON, so
classifying needs numpy only.

**How the recipe was chosen.** By a blocked cross-validation inside the rows before the test
block only (``within=0.85``: per class the first 85% of the capture, four contiguous test folds
in it), comparing candidates on the mean of overall accuracy, pointing accuracy and the mean
edited-shape accuracy (``bench_gesture.py --section selection`` prints the table); the test
block was looked at once, for the final figures.

The report has the seed's Table IV columns per split on the real rows, and the accuracy per
edited shape on the test block.

Example:
    >>> model, report = train_landmark_classifier("keypoint.csv")  # doctest: +SKIP
"""

from __future__ import annotations

import csv
import logging
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from deixis._deps import require
from deixis.errors import InputError
from deixis.perception.gesture import Ensemble, hand_features, pointing_probability
from deixis.perception.hand_shape import align_hand
from deixis.training.hand_edits import EDIT_PRESETS, SHAPES, close_fingers, make_shape, tilt
from deixis.training.mlp import train_mlp

__all__ = ["block_split", "close_fingers", "load_keypoint_csv", "train_landmark_classifier",
           "train_mlp"]

log = logging.getLogger(__name__)

POINTING_LABELS = {2}
ABSTAIN = (0.3, 0.7)
#: the shipped recipe (``deixis train-gesture --model landmarks`` uses it as is)
RECIPE = {"hidden": 96, "epochs": 200, "lr": 2e-3, "weight_decay": 1e-3, "patience": 20,
          "per_shape": 480, "test_per_shape": 200, "gap": 15, "noise": 0.02, "tilt_deg": 65.0,
          "members": 5, "pointing_weight": 1.5, "features": "v2", "tilt_copies": 2,
          "edits": "wide", "shape_tilt_deg": 25.0, "class_balance": False, "tta_squeeze_deg": 65.0}
TEST_ONLY_FLAT = "flat hand, a fist's tucked thumb (test only)"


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


def block_split(labels: np.ndarray, *, test_start: float = 0.85, frac: float = 0.15,
                gap: int = 15) -> dict[str, np.ndarray]:
    """Contiguous per-class blocks in capture order: row indices of train / validation / test.

    Per class, the test block is the rows at relative positions ``[test_start, test_start +
    frac)``, validation the ``frac`` before it (wrapping round), train the rest less the
    ``gap`` rows next to either block.
    """
    if not 0.0 <= test_start <= 1.0 - frac or not 0.0 < frac < 0.5:
        raise InputError(f"test_start must be in 0..{1 - frac:.2f} and frac in (0, 0.5), "
                         f"got {test_start} and {frac}")
    out: dict[str, list[np.ndarray]] = {"train": [], "validation": [], "test": []}
    for lab in np.unique(labels):
        idx = np.flatnonzero(labels == lab)
        n = len(idx)
        pos = np.arange(n) / n
        side = np.zeros(n, int)  # 0 train, 1 validation, 2 test
        side[(pos >= test_start) & (pos < test_start + frac)] = 2
        v0 = test_start - frac if test_start >= frac else 1.0 - frac
        side[(pos >= v0) & (pos < v0 + frac) & (side == 0)] = 1
        held = np.flatnonzero(side > 0)
        near = np.zeros(n, bool)
        for k in range(1, gap + 1):
            near[np.clip(held - k, 0, n - 1)] = True
            near[np.clip(held + k, 0, n - 1)] = True
        keep_tr = (side == 0) & ~near
        out["train"].append(idx[keep_tr])
        out["validation"].append(idx[side == 1])
        out["test"].append(idx[side == 2])
    return {k: np.sort(np.concatenate(v)) for k, v in out.items()}


def _shapes(pools: dict[int, np.ndarray], n: int, rng: np.random.Generator,
            preset: str, noise: float, tilt_deg: float) -> dict[str, np.ndarray]:
    out = {}
    for name in SHAPES:
        lm = make_shape(name, n, pools, rng, preset)
        if preset != "test" and tilt_deg > 0:
            lm = tilt(lm, rng, tilt_deg)
        out[name] = lm + rng.normal(0, noise, lm.shape)
    return out


def _table_row(p: np.ndarray, y: np.ndarray, band: tuple[float, float]) -> dict[str, Any]:
    pred = (p >= 0.5).astype(int)
    sure = (p <= band[0]) | (p >= band[1])
    return {
        "pointing": int((y == 1).sum()),
        "pointing_accuracy": float((pred[y == 1] == 1).mean()) if (y == 1).any() else None,
        "non_pointing": int((y == 0).sum()),
        "non_pointing_accuracy": float((pred[y == 0] == 0).mean()) if (y == 0).any() else None,
        "total": int(len(y)),
        "accuracy": float((pred == y).mean()),
        "abstained": float((~sure).mean()),
        "accuracy_abstain_wrong": float(((pred == y) & sure).mean()),
    }


def _weights(y: np.ndarray, pointing_weight: float, balance: bool) -> np.ndarray:
    """Per-row loss weights: pointing rows ``pointing_weight``; with ``balance`` the pointing and
    the not-pointing rows first each weigh half of the decided rows (unclear rows weigh 1)."""
    w = np.ones(len(y))
    if balance:
        pos, neg = y == 1.0, y == 0.0
        n = pos.sum() + neg.sum()
        w[pos] = n / (2.0 * max(int(pos.sum()), 1))
        w[neg] = n / (2.0 * max(int(neg.sum()), 1))
    return np.where(y == 1.0, pointing_weight * w, w)


def _training_sets(lm: np.ndarray, labels: np.ndarray, y_all: np.ndarray, feats: np.ndarray,
                   splits: dict[str, np.ndarray], r: dict[str, Any], rng: np.random.Generator
                   ) -> tuple[tuple[np.ndarray, ...], tuple[np.ndarray, ...]]:
    """(x, y, w) for training and for validation: real rows + edited shapes of that split."""
    out = []
    for name in ("train", "validation"):
        idx = splits[name]
        pools = {c: lm[idx[labels[idx] == c]] for c in (0, 1, 2)}
        shape_tilt = r["tilt_deg"] if r["shape_tilt_deg"] is None else r["shape_tilt_deg"]
        shapes = _shapes(pools, int(r["per_shape"]), rng, r["edits"], r["noise"], float(shape_tilt))
        xs, ys = [feats[idx]], [y_all[idx]]
        for _ in range(int(r["tilt_copies"]) if name == "train" else 0):
            # a copy of the real rows turned out of the image plane, jittered
            jittered = tilt(align_hand(lm[idx]), rng, r["tilt_deg"]) + rng.normal(0, r["noise"], (len(idx), 21, 2))
            xs.append(hand_features(jittered, r["features"]))
            ys.append(y_all[idx])
        for shape, slm in shapes.items():
            xs.append(hand_features(slm, r["features"]))
            ys.append(np.full(len(slm), SHAPES[shape].target))
        x, y = np.concatenate(xs), np.concatenate(ys)
        out.append((x, y, _weights(y, float(r["pointing_weight"]), bool(r["class_balance"]))))
    return out[0], out[1]


def _test_shapes(lm: np.ndarray, labels: np.ndarray, idx: np.ndarray, r: dict[str, Any],
                 rng: np.random.Generator) -> dict[str, np.ndarray]:
    """The edited shapes of the test block (test edit ranges), plus the test-only flat hand."""
    pools = {c: lm[idx[labels[idx] == c]] for c in (0, 1, 2)}
    n = int(r["test_per_shape"])
    shapes = _shapes(pools, n, rng, "test", r["noise"], 0.0)
    flat = make_shape("flat hand", n, pools, rng, replace(EDIT_PRESETS["test"], flat_thumb="donor"))
    shapes[TEST_ONLY_FLAT] = flat + rng.normal(0, r["noise"], flat.shape)
    return shapes


def _shape_row(p: np.ndarray, tgt: float) -> dict[str, Any]:
    row: dict[str, Any] = {"n": len(p), "target": "unclear" if tgt == 0.5 else
                           ("pointing" if tgt == 1 else "not_pointing"),
                           "abstained": float(((p > ABSTAIN[0]) & (p < ABSTAIN[1])).mean())}
    if tgt != 0.5:
        row["accuracy"] = float(((p >= 0.5) == (tgt == 1)).mean())
        row["accuracy_abstain_wrong"] = float(((p >= ABSTAIN[1]) if tgt == 1 else (p <= ABSTAIN[0])).mean())
    return row


def inside(labels: np.ndarray, within: float) -> np.ndarray:
    """Row indices of the first ``within`` fraction of each class in capture order (the rows
    before the test block), for a blocked cross-validation that never touches the test block."""
    keep = [idx[: int(round(within * len(idx)))] for idx in (np.flatnonzero(labels == c) for c in np.unique(labels))]
    return np.sort(np.concatenate(keep))


def train_landmark_classifier(csv_path: str | Path, *, seed: int = 0, test_start: float = 0.85,
                              within: float = 1.0, **recipe: Any) -> tuple[dict[str, Any], dict[str, Any]]:
    """Train on the CSV with the block split; returns (the model JSON to save, the report).

    ``within`` < 1 keeps only the first ``within`` of each class (see :func:`inside`) before
    splitting, for the recipe's cross-validation.

    The model is an ensemble of ``members`` MLPs (their probabilities averaged), each trained on
    its own draw of edited shapes and landmark jitter, all from the training block, all early
    stopped on the validation block. ``recipe`` overrides keys of :data:`RECIPE`.
    """
    unknown = set(recipe) - set(RECIPE)
    if unknown:
        raise InputError(f"unknown training settings {sorted(unknown)}; expected some of {sorted(RECIPE)}")
    r = {**RECIPE, **recipe}
    require("torch", "train")  # before any work: the MLPs are trained with torch
    lm, labels = load_keypoint_csv(csv_path)
    if within < 1.0:  # cross-validation inside the rows before the test block
        keep = inside(labels, within)
        lm, labels = lm[keep], labels[keep]
    if not {0, 1, 2} <= set(labels.tolist()):
        raise InputError(f"{csv_path}: expected rows of labels 0 (open), 1 (fist) and 2 (pointer)")
    splits = block_split(labels, test_start=test_start, gap=int(r["gap"]))
    y_all = np.isin(labels, list(POINTING_LABELS)).astype(float)
    feats = hand_features(lm, r["features"])
    members, epochs = [], []
    for k in range(int(r["members"])):
        rng = np.random.default_rng([seed, k])
        (x_tr, y_tr, w_tr), (x_va, y_va, w_va) = _training_sets(lm, labels, y_all, feats, splits, r, rng)
        mlp, history = train_mlp(x_tr, y_tr, x_va, y_va, w_tr=w_tr, w_va=w_va, seed=int(rng.integers(1 << 31)),
                                 hidden=int(r["hidden"]), epochs=int(r["epochs"]), lr=float(r["lr"]),
                                 weight_decay=float(r["weight_decay"]), patience=int(r["patience"]))
        members.append(mlp)
        epochs.append(len(history))
    model = Ensemble(tuple(members))
    sq = float(r["tta_squeeze_deg"] or 0.0)
    table = {name: _table_row(pointing_probability(model, lm[idx], r["features"], sq), y_all[idx].astype(int), ABSTAIN)
             for name, idx in splits.items()}
    test_shapes = _test_shapes(lm, labels, splits["test"], r, np.random.default_rng([seed, 1000]))
    shapes = {name: _shape_row(pointing_probability(model, slm, r["features"], sq),
                               SHAPES[name].target if name in SHAPES else 1.0)
              for name, slm in test_shapes.items()}
    report = {"table": table, "shapes": shapes, "epochs": epochs, "data": str(csv_path), "seed": seed,
              "test_start": test_start, "within": within, "recipe": r, "counts": {k: int(len(v)) for k, v in splits.items()}}
    model_json = {"kind": "deixis landmark gesture classifier", "classes": ["not_pointing", "pointing"],
                  "features": f"hand_shape {r['features']}", "trained_on": Path(csv_path).name, "seed": seed,
                  "split": f"contiguous blocks per class, test from {test_start:.2f}, gap {r['gap']}",
                  "abstain": list(ABSTAIN), "recipe": r, "table": table, "shapes": shapes,
                  "mlps": model.to_json()}
    return model_json, report
