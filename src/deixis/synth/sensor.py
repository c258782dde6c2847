"""Depth-sensor artefacts for rendered depth: the effects real RGB-D cameras show.

:func:`apply_depth_noise` turns an ideal z-depth render into a plausible sensor image:

- axial noise from a :mod:`deixis.noise` model (Kinect by default), depending on distance and
  incidence angle;
- lateral jitter (each reading is taken from a neighbour displaced by ~N(0, 0.5 px), Kinect's
  lateral noise is 0.5-1 px);
- disparity quantisation (Kinect v1: depth steps of ``2.85e-3 * z^2`` m, 1/8 px disparity);
- missing readings at grazing angles (probability rising from 0 at 70 deg to 1 at 85 deg) and
  beyond the range limit;
- flying pixels: at depth edges a fraction of pixels take a depth between the two sides.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from deixis.noise import NoiseModel, get_noise_model

__all__ = ["SensorArtefacts", "apply_depth_noise"]


@dataclass(frozen=True)
class SensorArtefacts:
    """Which artefacts to apply and how strongly (defaults: Kinect v1-like)."""

    noise: str | NoiseModel = "kinect"
    lateral_jitter_px: float = 0.5
    quantisation: float = 2.85e-3
    grazing_start_deg: float = 70.0
    grazing_end_deg: float = 85.0
    flying_pixel_fraction: float = 0.3
    edge_step_m: float = 0.1
    min_range_m: float = 0.4
    max_range_m: float = 6.0
    noise_scale: float = 1.0


def apply_depth_noise(depth_m: np.ndarray, normals: np.ndarray, rays: np.ndarray,
                      rng: np.random.Generator,
                      artefacts: SensorArtefacts | None = None) -> np.ndarray:
    """Apply sensor artefacts to an ideal z-depth image.

    Args:
        depth_m: (H, W) float32 ideal z depth, metres, 0 = nothing.
        normals: (H, W, 3) unit surface normals (camera frame) facing the camera.
        rays: (H, W, 3) unit viewing rays.
        rng: the random generator (seeded by the caller for determinism).
        artefacts: settings; ``SensorArtefacts(noise_scale=0)`` gives the ideal image back
            apart from range limits.

    Returns:
        (H, W) float32 noisy z depth, 0 = no reading.
    """
    a = artefacts or SensorArtefacts()
    h, w = depth_m.shape
    z = depth_m.astype(np.float64)
    valid = z > 0
    cos_t = np.clip(-np.einsum("ijk,ijk->ij", normals, rays), 0.0, 1.0)
    theta = np.arccos(cos_t)
    out = z.copy()
    if a.noise_scale > 0:
        if a.lateral_jitter_px > 0:
            du = np.rint(rng.normal(0, a.lateral_jitter_px, (h, w))).astype(np.int64)
            dv = np.rint(rng.normal(0, a.lateral_jitter_px, (h, w))).astype(np.int64)
            vv, uu = np.mgrid[0:h, 0:w]
            src_u = np.clip(uu + du, 0, w - 1)
            src_v = np.clip(vv + dv, 0, h - 1)
            out = z[src_v, src_u]
            theta = theta[src_v, src_u]
            valid = out > 0
        model = get_noise_model(a.noise)
        sigma = model.sigma(np.where(valid, out, 1.0), theta) * a.noise_scale
        out = out + rng.standard_normal((h, w)) * sigma
        if a.quantisation > 0:
            step = a.quantisation * out * out
            out = np.where(valid, np.round(out / np.maximum(step, 1e-6)) * step, 0.0)
        # grazing angles: readings drop out
        lo, hi = np.radians(a.grazing_start_deg), np.radians(a.grazing_end_deg)
        p_drop = np.clip((theta - lo) / max(hi - lo, 1e-6), 0.0, 1.0)
        out[rng.random((h, w)) < p_drop] = 0.0
        # flying pixels between the two sides of a depth edge
        if a.flying_pixel_fraction > 0:
            zc = np.where(valid, z, 0.0)
            right = np.zeros_like(zc)
            right[:, :-1] = zc[:, 1:]
            down = np.zeros_like(zc)
            down[:-1, :] = zc[1:, :]
            edge_r = valid & (right > 0) & (np.abs(right - zc) > a.edge_step_m)
            edge_d = valid & (down > 0) & (np.abs(down - zc) > a.edge_step_m)
            pick_r = edge_r & (rng.random((h, w)) < a.flying_pixel_fraction)
            pick_d = edge_d & (rng.random((h, w)) < a.flying_pixel_fraction)
            mix = rng.random((h, w))
            out = np.where(pick_r, zc * (1 - mix) + right * mix, out)
            out = np.where(pick_d, zc * (1 - mix) + down * mix, out)
    out[(out < a.min_range_m) | (out > a.max_range_m) | ~valid] = 0.0
    return out.astype(np.float32)
