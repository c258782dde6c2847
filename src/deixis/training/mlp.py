"""Training the landmark classifier's two-layer MLP with PyTorch (CPU), exported to numpy.

Torch is the ``train`` extra: this module needs it, the classifier does not. The trained
weights become a :class:`deixis.perception.gesture.MLP` (numpy inference), so the JSON model
that ships in the package runs without torch.

**Deterministic.** The initial weights and the mini-batch order are drawn from a numpy
generator seeded by ``seed``; torch runs on one thread with
``torch.use_deterministic_algorithms(True)``, in float64. Both torch settings are restored
afterwards (no global side effect). The same seed and data give the same weights.

Example:
    >>> mlp, history = train_mlp(x_tr, y_tr, x_va, y_va, hidden=96)  # doctest: +SKIP
"""

from __future__ import annotations

import logging
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

import numpy as np

from deixis._deps import require
from deixis.errors import InputError
from deixis.perception.gesture import MLP

__all__ = ["train_mlp"]

log = logging.getLogger(__name__)


@contextmanager
def _deterministic(torch: Any) -> Iterator[None]:
    """One thread and deterministic kernels for the block, torch's settings restored after."""
    threads = torch.get_num_threads()
    was_det = torch.are_deterministic_algorithms_enabled()
    torch.set_num_threads(1)
    torch.use_deterministic_algorithms(True)
    try:
        yield
    finally:
        torch.use_deterministic_algorithms(was_det)
        torch.set_num_threads(threads)


def _check(x: np.ndarray, y: np.ndarray, w: np.ndarray | None, name: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    x = np.asarray(x, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    if x.ndim != 2 or len(x) == 0 or y.shape != (len(x),):
        raise InputError(f"{name}: expected features (N, D) with N >= 1 and targets (N,), got {x.shape} and {y.shape}")
    if not (np.all(np.isfinite(x)) and np.all((y >= 0) & (y <= 1))):
        raise InputError(f"{name}: features must be finite and targets in 0..1")
    wt = np.ones(len(x)) if w is None else np.asarray(w, dtype=np.float64)
    if wt.shape != (len(x),) or not np.all(wt >= 0) or wt.sum() <= 0:
        raise InputError(f"{name}: weights must be (N,) = ({len(x)},), non-negative, not all zero; got {wt.shape}")
    return x, y, wt


def train_mlp(x_tr: np.ndarray, y_tr: np.ndarray, x_va: np.ndarray, y_va: np.ndarray, *,
              w_tr: np.ndarray | None = None, w_va: np.ndarray | None = None,
              hidden: int = 24, epochs: int = 300, lr: float = 3e-3, weight_decay: float = 1e-4,
              batch: int = 128, patience: int = 25, seed: int = 0) -> tuple[MLP, list[dict[str, float]]]:
    """Train a 2-layer MLP (softmax over 2 classes) with torch's Adam; early stopping on the
    validation loss; returns the best epoch's weights as a numpy :class:`MLP` and the history.

    Args:
        x_tr, x_va: (N, D) features of the training and validation sets.
        y_tr, y_va: (N,) targets in 0..1, the probability of pointing (0/1 labels or soft).
        w_tr, w_va: optional (N,) per-sample weights of the loss.
        hidden: hidden units; epochs, lr, batch, patience: Adam's settings and early stopping.
        weight_decay: L2 on the two weight matrices (added to the gradient, not on biases).
        seed: the initial weights and the batch order.

    Raises:
        MissingDependencyError: torch is not installed (``pip install 'deixis[train]'``).
    """
    torch = require("torch", "train")
    x_tr, y_tr, w_tr = _check(x_tr, y_tr, w_tr, "training set")
    x_va, y_va, w_va = _check(x_va, y_va, w_va, "validation set")
    if x_va.shape[1] != x_tr.shape[1]:
        raise InputError(f"validation features have {x_va.shape[1]} columns, training {x_tr.shape[1]}")
    rng = np.random.default_rng(seed)
    mean = x_tr.mean(axis=0)
    std = x_tr.std(axis=0) + 1e-6
    d = x_tr.shape[1]
    init = [rng.normal(0, np.sqrt(2 / d), (d, hidden)), np.zeros(hidden),
            rng.normal(0, np.sqrt(1 / hidden), (hidden, 2)), np.zeros(2)]

    def tensor(a: np.ndarray) -> Any:
        return torch.from_numpy(np.ascontiguousarray(a, dtype=np.float64))

    with _deterministic(torch):
        w1, b1, w2, b2 = (tensor(a).requires_grad_(True) for a in init)
        opt = torch.optim.Adam([{"params": [w1, w2], "weight_decay": weight_decay},
                                {"params": [b1, b2], "weight_decay": 0.0}], lr=lr)
        xt, xv = tensor((x_tr - mean) / std), tensor((x_va - mean) / std)
        tt, tv = (tensor(np.stack([1 - y, y], axis=1)) for y in (y_tr, y_va))
        wt, wv = tensor(w_tr), tensor(w_va)

        def loss(x: Any, t: Any, w: Any) -> Any:
            logp = torch.log_softmax(torch.relu(x @ w1 + b1) @ w2 + b2, dim=1)
            return (-(t * logp).sum(dim=1) * w).sum() / w.sum()

        best, best_params, wait, history = np.inf, None, 0, []
        for epoch in range(epochs):
            order = torch.from_numpy(rng.permutation(len(xt)))
            for i in range(0, len(order), batch):
                idx = order[i : i + batch]
                opt.zero_grad()
                loss(xt[idx], tt[idx], wt[idx]).backward()
                opt.step()
            with torch.no_grad():
                lv, lt = float(loss(xv, tv, wv)), float(loss(xt, tt, wt))
            history.append({"epoch": epoch + 1, "train_loss": lt, "val_loss": lv})
            if lv < best - 1e-5:
                best, wait = lv, 0
                best_params = [p.detach().numpy().copy() for p in (w1, b1, w2, b2)]
            else:
                wait += 1
                if wait >= patience:
                    break
        if best_params is None:
            best_params = [p.detach().numpy().copy() for p in (w1, b1, w2, b2)]
    log.debug("MLP: %d epochs, best validation loss %.4f", len(history), best)
    return MLP(mean, std, *best_params), history
