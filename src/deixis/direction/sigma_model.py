"""A learned ``sigma_deg`` for ``keypoint_refined``: two quantiles of the error, blended.

The log-linear sigma of :mod:`deixis.direction.uncertainty` cannot put 95% of the errors within
2 sigma once 68% are within 1: the errors have a heavy tail (a few near end-on or distant
fingers are off by 30-80 deg) that a single spread of one linear score does not foresee. This
model predicts two quantiles of ``log(axis error)`` instead, the 68% one ``q68`` and the 95% one
``q95``, each with a small perceptron (or a linear map) of the sigma model's features and the
refinement's inputs, and blends them:

    log(sigma_deg) = shift + blend * q68(x) + (1 - blend) * (q95(x) - log 2)

``blend`` and ``shift`` are set so that 68% of the training errors fall within 1 sigma and 95%
within 2 (on out-of-fold quantile predictions: see :mod:`deixis.training.sigma_quantile`). The
weights ship in the ``"sigma"`` block of ``refine_model.json``, trained with the refinement
(``benchmarks/train_direction_refine.py``) and loaded with it
(:attr:`deixis.direction.refine.RefineModel.sigma`); the leave-one-out tables of the README
check them on families no step saw.

Example:
    >>> from deixis.direction.refine import load_model
    >>> m = load_model().sigma
    >>> m is not None and m.n_features > 11  # the sigma features and the refinement's inputs
    True
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from deixis.errors import InputError

__all__ = ["QuantileNet", "QuantileSigma"]

_LOG2 = float(np.log(2.0))


@dataclass(frozen=True)
class QuantileNet:
    """``tanh(z @ w1 + b1) @ w2 + b2`` of standardised inputs ``z`` (no hidden layer when ``w1``
    has no columns: ``z @ w2 + b2``)."""

    w1: np.ndarray
    b1: np.ndarray
    w2: np.ndarray
    b2: float

    def __call__(self, z: np.ndarray) -> np.ndarray:
        h = np.tanh(z @ self.w1 + self.b1) if self.w1.shape[1] else z
        out: np.ndarray = h @ self.w2 + self.b2
        return out


@dataclass(frozen=True)
class QuantileSigma:
    """The blended-quantile sigma model (see the module docstring)."""

    mean: np.ndarray
    scale: np.ndarray
    q68: QuantileNet
    q95: QuantileNet
    blend: float
    shift: float
    meta: dict[str, Any]

    @property
    def n_features(self) -> int:
        return int(self.mean.shape[0])

    def log_sigma(self, x: np.ndarray) -> np.ndarray:
        """``log(sigma_deg)`` of (M, F) or (F,) feature vectors."""
        z = (np.asarray(x, dtype=np.float64) - self.mean) / self.scale
        out: np.ndarray = self.shift + self.blend * self.q68(z) + (1.0 - self.blend) * (self.q95(z) - _LOG2)
        return out

    def sigma_deg(self, x: np.ndarray) -> np.ndarray:
        out: np.ndarray = np.minimum(np.maximum(np.exp(self.log_sigma(x)), 0.5), 90.0)  # np.clip
        return out

    def to_json(self) -> dict[str, Any]:
        def net(n: QuantileNet) -> dict[str, Any]:
            return {"w1": n.w1.tolist(), "b1": n.b1.tolist(), "w2": n.w2.tolist(), "b2": n.b2}
        return {"mean": self.mean.tolist(), "scale": self.scale.tolist(), "q68": net(self.q68),
                "q95": net(self.q95), "blend": self.blend, "shift": self.shift, "meta": self.meta}

    @classmethod
    def from_json(cls, d: dict[str, Any]) -> QuantileSigma:
        try:
            mean = np.asarray(d["mean"], dtype=np.float64)
            scale = np.asarray(d["scale"], dtype=np.float64)
            nets = []
            for k in ("q68", "q95"):
                n = d[k]
                w1 = np.asarray(n["w1"], dtype=np.float64).reshape(len(mean), -1)
                b1 = np.asarray(n["b1"], dtype=np.float64)
                w2 = np.asarray(n["w2"], dtype=np.float64)
                width = w1.shape[1] or len(mean)
                if b1.shape != (w1.shape[1],) or w2.shape != (width,):
                    raise InputError(f"sigma model {k}: expected b1 ({w1.shape[1]},) and w2 ({width},), "
                                     f"got {b1.shape} and {w2.shape}")
                nets.append(QuantileNet(w1, b1, w2, float(n["b2"])))
            if scale.shape != mean.shape:
                raise InputError(f"sigma model: mean {mean.shape} and scale {scale.shape} differ")
            return cls(mean, scale, nets[0], nets[1], float(d["blend"]), float(d["shift"]),
                       dict(d.get("meta", {})))
        except (KeyError, TypeError, ValueError) as exc:
            raise InputError(f"sigma model: expected mean, scale, q68, q95 (w1, b1, w2, b2), blend "
                             f"and shift ({exc})") from exc

