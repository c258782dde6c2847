"""``keypoint_refined``: ``keypoint_line``'s candidate lines combined by a small learned model.

``keypoint_line`` makes several lines of the index finger on the way to its answer: the PCA
line of the finger's points, the depth regression along the 2D finger, the length prior, the
interpretation-plane correction, the depth geometry's ``distal_line`` and their weighted mean.
Each is written as two angles in the frame of the two 2D keypoints
(:func:`deixis.direction.keypoints.keypoint_frame`): ``theta`` toward the camera inside the
interpretation plane and ``phi`` out of it. A small multilayer perceptron (numpy inference;
weights in ``refine_model.json`` next to this module) reads those angles and the fit's
statistics (2D finger length, how side-on it looks, depth, point counts, the fits' sigmas)
and predicts the correction of ``keypoint_line``'s ``(theta, phi)``.

The shipped model was trained on all six families of :mod:`deixis.synth.variation` (seeds
other than the benchmark's and the check set's) with simulated detector keypoints; its size and
regularisation were chosen by leave-one-family-out cross-validation, and its sigma model
(:mod:`deixis.direction.sigma_model`, the file's ``"sigma"`` block) fitted on the out-of-fold corrections
(``benchmarks/train_direction_refine.py``, :mod:`deixis.training.refine_lofo`). What it does on
a family it never saw is estimated by the same procedure with one family (or one sensor's two
families) held out of every step: the README's leave-one-out table.

Without keypoints (or when ``keypoint_line`` falls back to ``distal_line``) it returns
``keypoint_line``'s answer unchanged.
"""

from __future__ import annotations

import inspect
import json
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

from deixis.camera import Intrinsics
from deixis.direction.keypoints import CANDIDATES, keypoint_line, keypoint_line_frame
from deixis.direction.sigma_model import QuantileSigma
from deixis.errors import InputError

__all__ = ["MODEL_PATH", "REFINE_FEATURES", "RefineModel", "keypoint_refined", "load_model",
           "refine_features", "wrap_axis_deg"]

#: The shipped model (written by ``benchmarks/train_direction_refine.py``).
MODEL_PATH = Path(__file__).with_name("refine_model.json")

_STATS = ("log_length_px", "side_on", "log_depth_m", "log_finger_points", "log_segment_points",
          "log_tip_points", "log_line_sigma_deg", "log_length_sigma_deg", "log_plane_sigma_deg",
          "log_disagree_deg", "radius_over_length")
#: Names of the model's inputs, in order.
REFINE_FEATURES: tuple[str, ...] = tuple(
    f"{a}_{c}" for c in CANDIDATES if c != "final" for a in ("dth", "dph", "has")) + (
    "th_final", "ph_final") + _STATS


def wrap_axis_deg(x: np.ndarray | float) -> np.ndarray:
    """An angle difference of two axes, wrapped to [-90, 90) degrees."""
    return (np.asarray(x, dtype=np.float64) + 90.0) % 180.0 - 90.0


def refine_features(info: dict[str, Any]) -> np.ndarray | None:
    """The model's input vector from ``keypoint_line``'s info (None without the frame angles).

    Candidates are given relative to the final line (``dth``/``dph``, degrees over 30, axis
    differences), a missing one as zeros with ``has = 0``.
    """
    if "th_final" not in info:
        return None
    th0, ph0 = float(info["th_final"]), float(info["ph_final"])
    out: list[float] = []
    for c in CANDIDATES:
        if c == "final":
            continue
        if f"th_{c}" in info:
            # wrap_axis_deg of a float: Python's float modulo is numpy's (floor) remainder
            out += [((float(info[f"th_{c}"]) - th0 + 90.0) % 180.0 - 90.0) / 30.0,
                    (float(info[f"ph_{c}"]) - ph0) / 30.0, 1.0]
        else:
            out += [0.0, 0.0, 0.0]
    out += [th0 / 90.0, ph0 / 30.0]
    length = float(info.get("length_px", 0.0))
    disagree = float(info.get("disagree_deg", 0.0))
    out += [
        np.log(length + 1.0),
        min(float(info.get("side_on", 0.0)), 3.0),
        np.log(max(float(info.get("z_med_m", 1.0)), 0.1)),
        np.log(float(info.get("finger_points", 1.0)) + 1.0),
        np.log(float(info.get("segment_points", 1.0)) + 1.0),
        np.log(float(info.get("tip_points", 0.0)) + 1.0),
        np.log(float(info.get("line_sigma_deg", 90.0)) + 0.1),
        np.log(min(float(info.get("length_sigma_deg", 90.0)), 90.0) + 0.1),
        np.log(min(float(info.get("plane_sigma_deg", 90.0)), 90.0) + 0.1),
        np.log((disagree if np.isfinite(disagree) else 0.0) + 1.0),
        min(float(info.get("radius_px", 0.0)) / max(length, 1.0), 2.0),
    ]
    return np.asarray(out, dtype=np.float64)


@dataclass(frozen=True)
class RefineModel:
    """A one-hidden-layer perceptron: ``tanh((x - mean) / scale @ w1 + b1) @ w2 + b2`` gives
    the (theta, phi) correction in degrees; ``sigma`` is the learned sigma fitted with it (the
    file's ``"sigma"`` block; None in a file without one: the log-linear weights apply)."""

    mean: np.ndarray
    scale: np.ndarray
    w1: np.ndarray
    b1: np.ndarray
    w2: np.ndarray
    b2: np.ndarray
    meta: dict[str, Any]
    sigma: QuantileSigma | None = None

    def predict(self, x: np.ndarray) -> np.ndarray:
        """(M, 2) or (2,) corrections (degrees) of (M, F) or (F,) feature vectors."""
        z = (np.asarray(x, dtype=np.float64) - self.mean) / self.scale
        out: np.ndarray = np.tanh(z @ self.w1 + self.b1) @ self.w2 + self.b2
        return out

    def to_json(self) -> dict[str, Any]:
        out = {"features": list(REFINE_FEATURES), "meta": self.meta,
               **{k: np.asarray(getattr(self, k)).tolist() for k in ("mean", "scale", "w1", "b1", "w2", "b2")}}
        return out if self.sigma is None else {**out, "sigma": self.sigma.to_json()}

    @classmethod
    def from_json(cls, d: dict[str, Any]) -> RefineModel:
        if list(d.get("features", [])) != list(REFINE_FEATURES):
            raise InputError("refinement model: its feature list does not match this version's "
                             f"REFINE_FEATURES ({len(REFINE_FEATURES)} features)")
        arr = {k: np.asarray(d[k], dtype=np.float64) for k in ("mean", "scale", "w1", "b1", "w2", "b2")}
        nf, nh = len(REFINE_FEATURES), arr["b1"].shape[0]
        if arr["w1"].shape != (nf, nh) or arr["w2"].shape != (nh, 2) or arr["b2"].shape != (2,):
            raise InputError(f"refinement model: expected w1 ({nf}, H), w2 (H, 2), b2 (2,); got "
                             f"{arr['w1'].shape}, {arr['w2'].shape}, {arr['b2'].shape}")
        sigma = None if d.get("sigma") is None else QuantileSigma.from_json(d["sigma"])
        return cls(meta=dict(d.get("meta", {})), sigma=sigma, **arr)


@lru_cache(maxsize=4)
def load_model(path: str | Path = MODEL_PATH) -> RefineModel:
    """The refinement model stored at ``path`` (the shipped one by default)."""
    return RefineModel.from_json(json.loads(Path(path).read_text()))


def apply_correction(info: dict[str, Any], frame: np.ndarray, delta_deg: np.ndarray) -> np.ndarray:
    """The unit direction at ``(theta_final, phi_final) + delta`` in a keypoint frame."""
    th = np.radians(float(info["th_final"]) + float(delta_deg[0]))
    ph = np.radians(float(info["ph_final"]) + float(delta_deg[1]))
    local = np.array([np.cos(ph) * np.cos(th), np.cos(ph) * np.sin(th), np.sin(ph)])
    d: np.ndarray = local @ frame
    return d


def keypoint_refined(points: np.ndarray, axes: np.ndarray, *,
                     index_mcp_px: np.ndarray | None = None, index_tip_px: np.ndarray | None = None,
                     intrinsics: Intrinsics | None = None,
                     model: str = "", **kwargs: Any,
                     ) -> tuple[np.ndarray, list[str], np.ndarray | None, dict[str, float]]:
    """``keypoint_line`` corrected by the learned model (see the module docstring).

    Args:
        points, axes, index_mcp_px, index_tip_px, intrinsics, **kwargs: as
            :func:`deixis.direction.keypoints.keypoint_line` (its parameters pass through).
        model: path of a model file; empty for the shipped one.

    Returns:
        As ``keypoint_line``; ``info`` adds ``correction_deg`` (how far the model moved the
        line).
    """
    mask, notes, d, info, frame = keypoint_line_frame(points, axes, index_mcp_px=index_mcp_px,
                                                      index_tip_px=index_tip_px, intrinsics=intrinsics,
                                                      **kwargs)
    # keypoint_line reports its frame angles (the model's input) exactly when it has a frame
    x = refine_features(info)
    if d is None or x is None or frame is None:
        return mask, notes, d, info
    m = load_model(model or MODEL_PATH)
    delta = np.minimum(np.maximum(m.predict(x), -60.0), 60.0)  # np.clip, without its wrapper
    d_new = apply_correction(info, frame, delta)
    corr = float(np.degrees(np.arccos(min(abs(float(d_new @ d)), 1.0))))  # clipped to [0, 1]
    return mask, [*notes, f"learned correction {corr:.1f} deg"], d_new, {**info, "correction_deg": corr}


def _refined_signature() -> inspect.Signature:
    """``keypoint_line``'s parameters plus ``model``, so the registry checks them by name."""
    base = inspect.signature(keypoint_line)
    params = list(base.parameters.values())
    extra = inspect.Parameter("model", inspect.Parameter.KEYWORD_ONLY, default="", annotation=str)
    return base.replace(parameters=[*params, extra])


keypoint_refined.__signature__ = _refined_signature()  # type: ignore[attr-defined]
