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
from functools import lru_cache

import numpy as np

from deixis.noise import NoiseModel, get_noise_model

__all__ = ["SensorArtefacts", "apply_depth_noise"]


@lru_cache(maxsize=4)
def _erfinv_grid(n: int) -> np.ndarray:
    """``erfinv(2 q - 1)`` at the midpoints ``q = (i + 0.5) / n``: quantiles of N(0, 1/2)."""
    from scipy.special import erfinv

    out = erfinv(2.0 * (np.arange(n) + 0.5) / n - 1.0)
    out.setflags(write=False)
    return out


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


def apply_depth_noise(depth_m: np.ndarray, cos_view: np.ndarray,
                      rng: np.random.Generator,
                      artefacts: SensorArtefacts | None = None) -> np.ndarray:
    """Apply sensor artefacts to an ideal z-depth image.

    Args:
        depth_m: (H, W) float32 ideal z depth, metres, 0 = nothing.
        cos_view: (H, W) cosine of the incidence angle (between the viewing ray and the surface
            normal), e.g. from :meth:`deixis.synth.primitives.Hit.surface_terms`.
        rng: the random generator (seeded by the caller for determinism).
        artefacts: settings; ``SensorArtefacts(noise_scale=0)`` gives the ideal image back
            apart from range limits.

    Returns:
        (H, W) float32 noisy z depth, 0 = no reading.
    """
    a = artefacts or SensorArtefacts()
    h, w = depth_m.shape
    z = depth_m.astype(np.float32)
    valid = z > 0
    cos_t = np.asarray(cos_view, np.float32)
    out = z.copy()
    if a.noise_scale > 0:
        if a.lateral_jitter_px > 0:
            # each reading comes from a neighbour displaced by round(N(0, jitter)) px, drawn
            # through a lookup table of 256 levels (cheaper than two Gaussian images)
            levels = np.rint(np.sqrt(2.0) * a.lateral_jitter_px
                             * _erfinv_grid(256)).astype(np.int64)
            r = rng.integers(0, 256, (2, h, w), dtype=np.uint8)
            lv = levels.astype(np.int32)
            src_u = np.clip(np.arange(w, dtype=np.int32)[None, :] + lv[r[0]], 0, w - 1)
            src_v = np.clip(np.arange(h, dtype=np.int32)[:, None] + lv[r[1]], 0, h - 1)
            flat = src_v * np.int32(w) + src_u
            out = z.reshape(-1)[flat]
            cos_t = cos_t.reshape(-1)[flat]
            valid = out > 0
        # the incidence angle only matters where it is large (Kinect's term above 60 deg)
        theta = np.zeros((h, w), np.float32)
        steep = cos_t < np.cos(np.radians(min(60.0, a.grazing_start_deg)))
        theta[steep] = np.arccos(np.clip(cos_t[steep], 0.0, 1.0))
        model = get_noise_model(a.noise)
        sigma = model.sigma(np.where(valid, out, 1.0), theta).astype(np.float32)
        out = out + rng.standard_normal((h, w), dtype=np.float32) * (sigma * a.noise_scale)
        if a.quantisation > 0:
            step = np.maximum(np.float32(a.quantisation) * out * out, np.float32(1e-6))
            out = np.where(valid, np.round(out / step) * step, np.float32(0.0))
        # grazing angles: readings drop out
        lo, hi = np.radians(a.grazing_start_deg), np.radians(a.grazing_end_deg)
        grazing = np.flatnonzero(theta > lo)
        if grazing.size:
            p_drop = np.clip((theta.reshape(-1)[grazing] - lo) / max(hi - lo, 1e-6), 0.0, 1.0)
            drop = grazing[rng.random(grazing.size) < p_drop]
            out.reshape(-1)[drop] = 0.0
        # flying pixels between the two sides of a depth edge
        if a.flying_pixel_fraction > 0:
            zc = np.where(valid, z, np.float32(0.0))
            for axis in (1, 0):
                if axis == 1:
                    a0, a1 = zc[:, :-1], zc[:, 1:]
                else:
                    a0, a1 = zc[:-1, :], zc[1:, :]
                edge2 = (np.abs(a1 - a0) > a.edge_step_m) & (a0 > 0) & (a1 > 0)
                rr, cc = np.nonzero(edge2)
                keep = rng.random(rr.size) < a.flying_pixel_fraction
                rr, cc = rr[keep], cc[keep]
                near = zc[rr, cc]
                other = zc[rr, cc + 1] if axis == 1 else zc[rr + 1, cc]
                mix = rng.random(rr.size, dtype=np.float32)
                out[rr, cc] = near * (1 - mix) + other * mix
    out[(out < a.min_range_m) | (out > a.max_range_m) | ~valid] = 0.0
    return out.astype(np.float32)
