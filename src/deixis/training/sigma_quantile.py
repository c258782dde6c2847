"""Fitting the blended-quantile sigma model of ``keypoint_refined`` (PyTorch, ``train`` extra).

Two quantile regressions of ``log(axis error)`` (pinball loss at 0.68 and 0.95, Adam, full
batch, L2 on the weights) on the sigma features and the refinement's inputs; the hidden width
(0 = linear) is chosen by cross-validation over groups of rows (generator families): each
group's quantiles are predicted by models fitted on the other groups, ``blend`` and ``shift``
are set on those out-of-group predictions (68% within 1 sigma, 95% within 2), and the width
whose per-group coverage stays closest to 68% / 95% wins. The final quantile models are fitted
on every row; ``blend`` and ``shift`` stay those of the out-of-group predictions, which carry
the error a model makes on rows it did not see.

Example:
    >>> model, table = fit_quantile_sigma(x, errors_deg, groups)  # doctest: +SKIP
    >>> model.sigma_deg(x[:3])  # doctest: +SKIP
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from deixis.direction.sigma_model import QuantileNet, QuantileSigma

__all__ = ["SIGMA_GRID", "calibrate_blend", "fit_quantile_net", "fit_quantile_sigma"]

#: Hidden widths the cross-validation chooses among (0: a linear map).
SIGMA_GRID: tuple[int, ...] = (0, 8, 16, 32)
_LOG2 = float(np.log(2.0))


def fit_quantile_net(z: np.ndarray, y: np.ndarray, q: float, hidden: int, *, weight_decay: float = 1e-3,
                     epochs: int = 800, lr: float = 0.01, seed: int = 0) -> QuantileNet:
    """A quantile-``q`` regression of ``y`` on standardised inputs ``z`` (seeded)."""
    from deixis._deps import require

    torch = require("torch", "train")
    torch.manual_seed(seed)
    zt = torch.tensor(z, dtype=torch.float32)
    yt = torch.tensor(y, dtype=torch.float32)
    if hidden:
        net = torch.nn.Sequential(torch.nn.Linear(z.shape[1], hidden), torch.nn.Tanh(), torch.nn.Linear(hidden, 1))
        last = net[2]
    else:
        net = last = torch.nn.Linear(z.shape[1], 1)
    with torch.no_grad():
        last.bias.fill_(float(np.quantile(y, q)))
    opt = torch.optim.Adam(net.parameters(), lr=lr)
    for _ in range(epochs):
        opt.zero_grad()
        r = yt - net(zt)[:, 0]
        l2 = sum((p**2).sum() for n, p in net.named_parameters() if n.endswith("weight"))
        loss = torch.maximum(q * r, (q - 1.0) * r).mean() + weight_decay * l2
        loss.backward()
        opt.step()
    w = {n: p.detach().double().numpy() for n, p in net.named_parameters()}
    if hidden:
        return QuantileNet(w["0.weight"].T.copy(), w["0.bias"].copy(), w["2.weight"][0].copy(), float(w["2.bias"][0]))
    return QuantileNet(np.zeros((z.shape[1], 0)), np.zeros(0), w["weight"][0].copy(), float(w["bias"][0]))


def calibrate_blend(q68: np.ndarray, q95: np.ndarray, y: np.ndarray) -> tuple[float, float]:
    """(blend, shift) putting 68% of ``y`` (log errors) within 1 sigma and as near 95% as the
    blend grid allows within 2."""
    best: tuple[float, float, float] | None = None
    for blend in np.linspace(-0.5, 1.5, 81):
        z = blend * q68 + (1.0 - blend) * (q95 - _LOG2)
        shift = float(np.quantile(y - z, 0.68))
        miss = abs(float(np.mean(y <= shift + z + _LOG2)) - 0.95)
        if best is None or miss < best[0]:
            best = (miss, float(blend), shift)
    assert best is not None  # the grid is not empty
    return best[1], best[2]


def fit_quantile_sigma(x: np.ndarray, errors_deg: np.ndarray, groups: Sequence[Any] | np.ndarray,
                       grid: Sequence[int] = SIGMA_GRID, epochs: int = 800,
                       meta: dict[str, Any] | None = None) -> tuple[QuantileSigma, list[dict[str, Any]]]:
    """The sigma model for inputs ``x`` (M, F) and axis errors, its width chosen by leaving one
    group out at a time (see the module docstring).

    Returns:
        (the model, a table row per width: mean deviation of the groups' coverage from 68% and
        95%, the blend and shift).
    """
    x = np.asarray(x, dtype=np.float64)
    y = np.log(np.maximum(np.asarray(errors_deg, dtype=np.float64), 0.05))
    g = np.asarray(groups)
    labels = sorted(set(g.tolist()))
    if len(labels) < 2:
        raise ValueError(f"fit_quantile_sigma needs two groups or more, got {len(labels)}")
    mean = x.mean(axis=0)
    scale = x.std(axis=0)
    scale[scale < 1e-6] = 1.0
    z = (x - mean) / scale
    table, best = [], None
    for hidden in grid:
        pred = np.zeros((2, len(y)))
        for lab in labels:
            te = g == lab
            for k, q in enumerate((0.68, 0.95)):
                pred[k, te] = fit_quantile_net(z[~te], y[~te], q, hidden, epochs=epochs)(z[te])
        blend, shift = calibrate_blend(pred[0], pred[1], y)
        ls = shift + blend * pred[0] + (1.0 - blend) * (pred[1] - _LOG2)
        dev = float(np.mean([abs(np.mean(y[g == lab] <= ls[g == lab]) - 0.68)
                             + abs(np.mean(y[g == lab] <= ls[g == lab] + _LOG2) - 0.95) for lab in labels]))
        table.append({"hidden": hidden, "coverage_deviation": dev, "blend": blend, "shift": shift,
                      "within_1sigma": float(np.mean(y <= ls)), "within_2sigma": float(np.mean(y <= ls + _LOG2))})
        if best is None or dev < best[0]:
            best = (dev, hidden, blend, shift)
    assert best is not None  # the grid is not empty
    _, hidden, blend, shift = best
    nets = [fit_quantile_net(z, y, q, hidden, epochs=epochs) for q in (0.68, 0.95)]
    model = QuantileSigma(mean, scale, nets[0], nets[1], blend, shift,
                          {"hidden": hidden, "rows": int(len(y)), "groups": [str(v) for v in labels],
                           "chosen_by": "leave-one-group-out coverage", **(meta or {})})
    return model, table
