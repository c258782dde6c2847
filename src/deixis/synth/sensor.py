"""Depth-sensor artefacts for rendered depth: the effects real RGB-D cameras show.

:func:`apply_depth_noise` turns an ideal z-depth render into a plausible sensor image:

- axial noise from a :mod:`deixis.noise` model (Kinect by default), depending on distance and
  incidence angle;
- lateral jitter (each reading is taken from a neighbour displaced by ~N(0, 0.5 px), Kinect's
  lateral noise is 0.5-1 px);
- disparity quantisation: the noise model's ``quantisation_step_m`` (Kinect v1: depth steps of
  ``2.85e-3 * z^2`` m, 1/8 px disparity; ``quantise=False`` turns it off);
- missing readings at grazing angles (probability rising from 0 at 70 deg to 1 at 85 deg) and
  beyond the range limit;
- flying pixels: at depth edges a fraction of pixels take a depth between the two sides.

Three sensor presets (:data:`SENSORS`, by name through :func:`sensor_artefacts`):

- ``kinect_v1`` (the defaults above);
- ``realsense_d435``: stereo disparity noise growing with ``z^2`` (Intel's RMS formula), 1/32 px
  disparity steps, *edge fattening* (the matcher's window drags foreground depth 1-3 px over
  the background), the occlusion *shadow* left of foreground objects (background the second
  imager cannot see, ``f b (1/z_bg - 1/z_fg)`` px wide), speckle holes, and *no depth on thin
  structures*: a foreground part narrower than the matcher's window (a finger 2 m away) reads
  the surface behind it beyond a few pixels from a wider part (as measured on the real D435
  recording: the distal half of a finger reads the wall);
- ``azure_kinect``: time of flight, small noise and no quantisation, wide *flying pixels*
  (mixed returns stretched along the viewing ray over two pixels at every depth edge) and
  *multipath* (a surface within 15 cm in front of another reads farther, by a share of the gap).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from deixis.noise import NoiseModel, get_noise_model

__all__ = ["SENSORS", "SensorArtefacts", "apply_depth_noise", "sensor_artefacts"]


@lru_cache(maxsize=4)
def _erfinv_grid(n: int) -> np.ndarray:
    """``erfinv(2 q - 1)`` at the midpoints ``q = (i + 0.5) / n``: quantiles of N(0, 1/2)."""
    from scipy.special import erfinv

    out: np.ndarray = erfinv(2.0 * (np.arange(n) + 0.5) / n - 1.0)
    out.setflags(write=False)
    return out


@dataclass(frozen=True)
class SensorArtefacts:
    """Which artefacts to apply and how strongly (defaults: Kinect v1-like)."""

    noise: str | NoiseModel = "kinect"
    lateral_jitter_px: float = 0.5
    #: round depth to the noise model's quantisation step (``NoiseModel.quantisation_step_m``)
    quantise: bool = True
    grazing_start_deg: float = 70.0
    grazing_end_deg: float = 85.0
    flying_pixel_fraction: float = 0.3
    edge_step_m: float = 0.1
    min_range_m: float = 0.4
    max_range_m: float = 6.0
    noise_scale: float = 1.0
    #: stereo: foreground depth spreads this many pixels over the background at edges
    edge_fattening_px: int = 0
    #: stereo: baseline (m) for the occlusion shadow left of foreground objects (0: none)
    shadow_baseline_m: float = 0.0
    #: stereo: a foreground structure narrower than this many pixels (a distant finger) has no
    #: depth of its own beyond about half of it from a wider part: it reads the surface behind
    #: it, mixed in near the transition (the matcher's window sees mostly the background; 0: off)
    thin_structure_px: int = 0
    #: fraction of pixels lost in speckle holes (clusters of about 4x4 px)
    hole_fraction: float = 0.0
    #: time of flight: flying pixels over this many pixels on each side of an edge
    flying_width_px: int = 1
    #: time of flight: share of the gap to a surface behind (within 15 cm) added to the depth
    multipath: float = 0.0


#: Sensor presets by name (see the module docstring).
SENSORS: dict[str, SensorArtefacts] = {
    "kinect_v1": SensorArtefacts(),
    "realsense_d435": SensorArtefacts(noise="realsense_d4xx", lateral_jitter_px=0.3,
                                      grazing_start_deg=75.0, grazing_end_deg=88.0,
                                      flying_pixel_fraction=0.1, edge_fattening_px=2,
                                      shadow_baseline_m=0.050, hole_fraction=0.02, thin_structure_px=5,
                                      min_range_m=0.3, max_range_m=8.0),
    "azure_kinect": SensorArtefacts(noise="azure_kinect", lateral_jitter_px=0.2,
                                    grazing_start_deg=72.0, grazing_end_deg=86.0,
                                    flying_pixel_fraction=0.6, flying_width_px=2, multipath=0.3,
                                    min_range_m=0.5, max_range_m=5.5),
}


def sensor_artefacts(name: str) -> SensorArtefacts:
    """A sensor preset by name (``kinect_v1``, ``realsense_d435``, ``azure_kinect``)."""
    try:
        return SENSORS[name]
    except KeyError:
        from deixis.errors import InputError

        raise InputError(f"unknown sensor {name!r}; expected one of {sorted(SENSORS)}") from None


def _edge_fatten(z: np.ndarray, out: np.ndarray, k: int, step: float, rng: np.random.Generator) -> None:
    """Background pixels within ``k`` px (horizontally) of a nearer edge take its depth."""
    import cv2

    far = np.where(z > 0, z, np.float32(1e3)).astype(np.float32)
    nearest = cv2.erode(far, np.ones((1, 2 * k + 1), np.uint8))
    fat = (nearest < far - step) & (nearest < 1e3) & (rng.random(z.shape, dtype=np.float32) < 0.7)
    out[fat] = nearest[fat]


def _thin_structures(z: np.ndarray, out: np.ndarray, k: int, step: float, far_m: float,
                     rng: np.random.Generator) -> None:
    """Pixels of foreground structures narrower than ``k`` px read the depth behind them.

    A grey closing of the depth (largest, then smallest over a ``k`` x ``k`` window) fills in
    near structures narrower than the window with the background around them; where it lies
    more than ``step`` behind the surface, the reading is the background's, mixed with the
    surface's by a random share next to where the structure keeps its depth.
    """
    import cv2

    zz = np.where(z > 0, z, np.float32(far_m)).astype(np.float32)
    kernel = np.ones((k, k), np.uint8)
    closed = cv2.erode(cv2.dilate(zz, kernel), kernel)
    thin = (z > 0) & (closed - zz > step)
    if not thin.any():
        return
    # the share of background: full far from where the structure keeps its depth, mixed next to it
    # next to a pixel of the same surface that keeps its depth (the palm the finger leaves)
    kept_z = np.where((z > 0) & ~thin, zz, np.float32(far_m))
    near_kept = thin & (cv2.erode(kept_z, np.ones((3, 3), np.uint8)) < zz + step)
    share = np.ones(z.shape, np.float32)
    share[near_kept] = rng.uniform(0.0, 1.0, int(near_kept.sum())).astype(np.float32)
    bg = closed[thin]
    val = out[thin] * (1 - share[thin]) + bg * share[thin]
    out[thin] = np.where(bg >= far_m, np.float32(0.0), val)


def _stereo_shadow(z: np.ndarray, focal_px: float, baseline_m: float) -> np.ndarray:
    """Mask of background pixels the second imager (to the right) cannot see."""
    disp = np.where(z > 0, focal_px * baseline_m / np.maximum(z, 1e-3), 0.0).astype(np.float32)
    shadow = np.zeros(z.shape, bool)
    max_shift = int(min(48, np.ceil(float(disp.max(initial=0.0)))))
    for s in range(1, max_shift + 1):
        # a pixel s columns to the right with s px more disparity hides this one
        shadow[:, :-s] |= disp[:, s:] - disp[:, :-s] > s
    return shadow


def _multipath(z: np.ndarray, out: np.ndarray, share: float) -> None:
    """A surface in front of another one within 15 cm reads farther by ``share`` of the gap."""
    import cv2

    valid = (z > 0).astype(np.float32)
    win = (15, 15)
    s = cv2.blur(np.where(z > 0, z, 0).astype(np.float32), win)
    n = cv2.blur(valid, win)
    mean = np.where(n > 0, s / np.maximum(n, 1e-6), 0)
    gap = mean - z
    near = (z > 0) & (gap > 0) & (gap < 0.15)
    out[near] += np.float32(share) * gap[near] * (1.0 - gap[near] / 0.15)


def apply_depth_noise(depth_m: np.ndarray, cos_view: np.ndarray,
                      rng: np.random.Generator,
                      artefacts: SensorArtefacts | None = None, focal_px: float = 525.0) -> np.ndarray:
    """Apply sensor artefacts to an ideal z-depth image.

    Args:
        depth_m: (H, W) float32 ideal z depth, metres, 0 = nothing.
        cos_view: (H, W) cosine of the incidence angle (between the viewing ray and the surface
            normal), e.g. from :meth:`deixis.synth.primitives.Hit.surface_terms`.
        rng: the random generator (seeded by the caller for determinism).
        artefacts: settings; ``SensorArtefacts(noise_scale=0)`` gives the ideal image back
            apart from range limits.
        focal_px: the camera's focal length (the stereo shadow's width).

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
        step = model.quantisation_step_m(out).astype(np.float32) if a.quantise else None
        if step is not None and np.any(step > 0):  # time of flight has no disparity steps
            step = np.maximum(step, np.float32(1e-6))
            out = np.where(valid, np.round(out / step) * step, np.float32(0.0))
        # grazing angles: readings drop out
        lo, hi = np.radians(a.grazing_start_deg), np.radians(a.grazing_end_deg)
        grazing = np.flatnonzero(theta > lo)
        if grazing.size:
            p_drop = np.clip((theta.reshape(-1)[grazing] - lo) / max(hi - lo, 1e-6), 0.0, 1.0)
            drop = grazing[rng.random(grazing.size) < p_drop]
            out.reshape(-1)[drop] = 0.0
        if a.multipath > 0:
            _multipath(z, out, a.multipath)
        if a.edge_fattening_px > 0:
            _edge_fatten(z, out, a.edge_fattening_px, a.edge_step_m, rng)
        if a.thin_structure_px > 1:
            _thin_structures(z, out, a.thin_structure_px, a.edge_step_m, a.max_range_m, rng)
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
                for extra in range(1, a.flying_width_px):
                    # wider mixed returns: the neighbour on the far side of the edge too
                    r2, c2 = (rr, np.minimum(cc + 1 + extra - 1, w - 1)) if axis == 1 else \
                        (np.minimum(rr + 1 + extra - 1, h - 1), cc)
                    m2 = rng.random(rr.size, dtype=np.float32)
                    out[r2, c2] = near * (1 - m2) + other * m2
        if a.hole_fraction > 0:
            import cv2

            small = (rng.random((h // 4 + 1, w // 4 + 1)) < a.hole_fraction).astype(np.uint8)
            holes = cv2.resize(small, (w, h), interpolation=cv2.INTER_NEAREST).astype(bool)
            out[holes] = 0.0
        if a.shadow_baseline_m > 0:
            out[_stereo_shadow(z, focal_px, a.shadow_baseline_m)] = 0.0
    out[(out < a.min_range_m) | (out > a.max_range_m) | ~valid] = 0.0
    return out.astype(np.float32)
