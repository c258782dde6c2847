"""Training the seed's pointing-gesture CNN with PyTorch on CPU, exported to ONNX.

Architecture (after the seed's Fig. 3, a small LeNet-like two-class CNN): three blocks of 3x3
convolution + ReLU + 2x2 max pooling (32, 64, 128 channels), a 128-unit dense layer with ReLU
and dropout, and a 2-unit output (class 1 = pointing). Input: 64 x 64 grayscale in 0..1.

Data: the seed's classification layout (``pointing/`` and ``non_pointing/`` folders, optionally
under ``train/ val/ test/``; without split folders a seeded, shuffled 70/15/15 split is made: give split folders, e.g.
from :func:`deixis.training.crops.write_gesture_set`, whose blocks follow the capture). Training
augments with horizontal flips, small rotations and brightness changes, reports the validation
accuracy each epoch, stops early when the validation balanced accuracy (the mean of the two
classes' accuracies) stops improving, and exports the best weights.

Example:
    >>> report = train_gesture_cnn("gestures/", "gesture.onnx", epochs=20)  # doctest: +SKIP
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from deixis._deps import require
from deixis.errors import InputError
from deixis.io.images import read_color
from deixis.io.isl import read_gesture_set
from deixis.perception.gesture_cnn import CROP_SIZE, preprocess_crops

__all__ = ["build_model", "train_gesture_cnn"]

log = logging.getLogger(__name__)


def build_model() -> Any:
    """The CNN as a ``torch.nn.Module``."""
    torch = require("torch", "train")
    nn = torch.nn
    return nn.Sequential(
        nn.Conv2d(1, 32, 3, padding=1), nn.ReLU(), nn.MaxPool2d(2),
        nn.Conv2d(32, 64, 3, padding=1), nn.ReLU(), nn.MaxPool2d(2),
        nn.Conv2d(64, 128, 3, padding=1), nn.ReLU(), nn.MaxPool2d(2),
        nn.Flatten(), nn.Linear(128 * (CROP_SIZE // 8) ** 2, 128), nn.ReLU(), nn.Dropout(0.3),
        nn.Linear(128, 2),
    )


def _load(paths: list[Path]) -> np.ndarray:
    crops = []
    for p in paths:
        try:
            crops.append(read_color(p))
        except InputError as exc:
            raise InputError(f"gesture crop {p}: {exc}") from None
    return preprocess_crops(crops)


def _augment(x: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    out = x.copy()
    flip = rng.random(len(out)) < 0.5
    out[flip] = out[flip, :, :, ::-1]
    for i in range(len(out)):
        ang = rng.uniform(-20, 20)
        m = cv2.getRotationMatrix2D((CROP_SIZE / 2, CROP_SIZE / 2), ang, rng.uniform(0.9, 1.1))
        out[i, 0] = cv2.warpAffine(out[i, 0], m, (CROP_SIZE, CROP_SIZE), borderMode=cv2.BORDER_REFLECT)
    out *= rng.uniform(0.7, 1.3, (len(out), 1, 1, 1)).astype(np.float32)
    return np.asarray(np.clip(out, 0.0, 1.0))


def train_gesture_cnn(data_dir: str | Path, out_path: str | Path, *, epochs: int = 20,
                      batch_size: int = 32, lr: float = 1e-3, patience: int = 5, seed: int = 0,
                      threads: int | None = None,
                      on_epoch: Callable[[dict[str, float]], None] | None = None) -> dict[str, Any]:
    """Train, early-stop on validation accuracy, export ONNX; returns a report.

    Args:
        data_dir: the classification data set.
        out_path: the ONNX file to write.
        epochs, batch_size, lr, patience: training settings.
        seed: seeds the split, the initialisation and the augmentation.
        threads: torch CPU threads (default: torch's).
        on_epoch: called with each epoch's figures (``epoch, train_loss, val_accuracy``).

    Returns:
        counts per split and class, per-epoch history, test accuracy (pointing and
        non-pointing separately, like the seed's Table IV), the path written.
    """
    torch = require("torch", "train")
    crops = read_gesture_set(data_dir)
    rng = np.random.default_rng(seed)
    torch.manual_seed(seed)
    if threads:
        torch.set_num_threads(threads)
    splits: dict[str, list[int]] = {"train": [], "val": [], "test": []}
    if all(c.split for c in crops):
        for i, c in enumerate(crops):
            splits[c.split].append(i)
    else:
        for lab in (0, 1):
            idx = rng.permutation([i for i, c in enumerate(crops) if c.label == lab]).tolist()
            a, b = int(0.7 * len(idx)), int(0.85 * len(idx))
            splits["train"] += idx[:a]
            splits["val"] += idx[a:b]
            splits["test"] += idx[b:]
    if not splits["train"] or not splits["val"]:
        raise InputError(f"gesture data set {data_dir}: needs training and validation crops")
    labels = np.array([c.label for c in crops])
    if len(set(labels[splits["train"]].tolist())) < 2:
        raise InputError(f"gesture data set {data_dir}: the training split needs both classes")
    x = _load([c.path for c in crops])
    model = build_model()
    opt = torch.optim.Adam(model.parameters(), lr=lr)
    loss_fn = torch.nn.CrossEntropyLoss()
    xv = torch.from_numpy(x[splits["val"]])
    yv = labels[splits["val"]]
    best_bal, best_acc, best_state, wait, history = -1.0, -1.0, None, 0, []
    tr = np.asarray(splits["train"])
    for epoch in range(1, epochs + 1):
        t0 = time.perf_counter()
        model.train()
        order = rng.permutation(tr)
        total = 0.0
        for i in range(0, len(order), batch_size):
            idx = order[i : i + batch_size]
            xb = torch.from_numpy(_augment(x[idx], rng))
            yb = torch.from_numpy(labels[idx]).long()
            opt.zero_grad()
            loss = loss_fn(model(xb), yb)
            loss.backward()
            opt.step()
            total += float(loss.item()) * len(idx)
        model.eval()
        with torch.no_grad():
            pred = model(xv).argmax(dim=1).numpy()
        acc = float((pred == yv).mean())
        # early stopping on the balanced accuracy: with few pointing crops, "never pointing"
        # would otherwise look like the best epoch
        bal = float(np.mean([(pred[yv == c] == c).mean() for c in (0, 1) if (yv == c).any()]))
        rec = {"epoch": epoch, "train_loss": total / len(tr), "val_accuracy": acc,
               "val_balanced_accuracy": bal, "seconds": time.perf_counter() - t0}
        history.append(rec)
        log.info("epoch %d: train loss %.4f, validation accuracy %.3f", epoch, rec["train_loss"], acc)
        if on_epoch:
            on_epoch(rec)
        if bal > best_bal:
            best_bal, best_acc, wait = bal, acc, 0
            best_state = {k: v.clone() for k, v in model.state_dict().items()}
        else:
            wait += 1
            if wait >= patience:
                log.info("early stop after epoch %d", epoch)
                break
    if best_state is not None:
        model.load_state_dict(best_state)
    model.eval()

    def table(idx: list[int]) -> dict[str, Any]:
        if not idx:
            return {"pointing": 0, "non_pointing": 0}
        with torch.no_grad():
            pr = model(torch.from_numpy(x[idx])).argmax(dim=1).numpy()
        y = labels[idx]
        return {"pointing": int((y == 1).sum()), "pointing_accuracy": float((pr[y == 1] == 1).mean()) if (y == 1).any() else None,
                "non_pointing": int((y == 0).sum()), "non_pointing_accuracy": float((pr[y == 0] == 0).mean()) if (y == 0).any() else None,
                "total": int(len(y)), "accuracy": float((pr == y).mean())}

    out = Path(out_path)
    out.parent.mkdir(parents=True, exist_ok=True)
    torch.onnx.export(model, torch.zeros(1, 1, CROP_SIZE, CROP_SIZE), str(out), input_names=["input"],
                      output_names=["logits"], dynamic_axes={"input": {0: "n"}, "logits": {0: "n"}},
                      opset_version=17, dynamo=False)
    return {"model": str(out), "epochs_run": len(history), "best_val_accuracy": best_acc,
            "history": history, "table": {k: table(v) for k, v in splits.items()}}
