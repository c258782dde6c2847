"""Synthetic data sets with the seed's mix of distances, written in the isl format.

Example (the seed's 184-frame mix):
    >>> write_synth_dataset("synth184", seed=7)  # doctest: +SKIP
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

from deixis.errors import InputError
from deixis.synth.scene import SynthSample, render_pointing_scene

__all__ = ["SEED_MIX", "band_plan", "iter_synth_samples", "sample_meta", "write_synth_dataset"]

log = logging.getLogger(__name__)

#: The seed's Table II: 42 close, 116 far, 26 distant frames (184 in all).
SEED_MIX: dict[str, int] = {"close": 42, "far": 116, "distant": 26}


def band_plan(count: int | None = None, mix: dict[str, int] | None = None) -> list[str]:
    """The band of each frame: the seed's mix, scaled to ``count`` frames when given.

    Bands are interleaved (not sorted), so any prefix of the plan has roughly the mix.
    """
    mix = dict(mix or SEED_MIX)
    total = sum(mix.values())
    if count is None:
        count = total
    if count < 1:
        raise InputError(f"count must be >= 1, got {count}")
    want = {b: n * count / total for b, n in mix.items()}
    plan: list[str] = []
    made = dict.fromkeys(mix, 0)
    for i in range(count):
        # the band furthest behind its share
        b = max(mix, key=lambda k: want[k] * (i + 1) / count - made[k])
        made[b] += 1
        plan.append(b)
    return plan


def iter_synth_samples(count: int | None = None, seed: int = 0,
                       mix: dict[str, int] | None = None, family: str | None = None,
                       **scene_kwargs: Any) -> Iterator[SynthSample]:
    """Render the frames of a data set one by one (deterministic in ``seed``).

    ``family``: None for the seed's variations (the original generator, same frames as
    before), ``"wide"`` or a family name of :data:`deixis.synth.variation.FAMILIES` for the
    wide randomisation; each family draws its own scenes (its index joins the seed).
    """
    if family is None:
        for i, band in enumerate(band_plan(count, mix)):
            yield render_pointing_scene(seed=[seed, i], band=band, **scene_kwargs)
        return
    from deixis.synth.variation import FAMILIES, get_family

    var = get_family(family)
    fam_idx = list(FAMILIES).index(var.name) + 1 if var.name in FAMILIES else 99
    for i, band in enumerate(band_plan(count, mix)):
        yield render_pointing_scene(seed=[seed, fam_idx, i], band=band, variation=var,
                                    **scene_kwargs)


def sample_meta(sample: SynthSample) -> dict[str, Any]:
    """The ground truth deixis stores beside an isl sample (``meta/img{N}.json``)."""
    h = sample.truth.hand
    person = sample.truth.people[h.person]
    return {
        "source": "deixis.synth",
        "band": h.band,
        "form": h.form,
        "distance_m": h.distance_m,
        "arm": h.arm,
        "person": h.person,
        "person_box": list(person.box.xyxy) if person.box else None,
        "human_center": person.center.tolist(),
        "fingertip": h.fingertip.tolist(),
        "mcp": h.mcp.tolist(),
        "direction_world": h.direction_world.tolist(),
        "cam2world": sample.frame.camera.cam2world.tolist(),
        "keypoints_cam": {k: v.tolist() for k, v in person.keypoints_cam.items()},
        # the pointing hand's 2D index keypoints (what a hand-landmark detector gives)
        "index_mcp_px": person.keypoints_px[f"{h.arm}_index_mcp"].tolist(),
        "index_tip_px": person.keypoints_px[f"{h.arm}_index_tip"].tolist(),
        "angle_to_los_deg": h.angle_to_los_deg,
        "factors": dict(h.factors),
    }


def write_synth_dataset(out: str | Path, count: int | None = None, seed: int = 0, *,
                        fmt: str = "isl", overwrite: bool = False,
                        progress: Callable[[int, int], None] | None = None,
                        family: str | None = None) -> Path:
    """Render a data set and write it (``fmt="isl"``: the seed's layout plus ``meta/``).

    Args:
        out: output folder.
        count: frames; None gives the seed's mix of 184.
        seed: the generator seed.
        overwrite: replace existing files.
        progress: called as ``progress(done, total)`` after each frame.
        family: the wide randomisation's family (see :func:`iter_synth_samples`); None: the
            seed's variations.
    """
    if fmt != "isl":
        raise InputError(f"format must be 'isl', got {fmt!r}")
    from deixis.io.isl import write_isl_sample

    folder = Path(out)
    plan = band_plan(count)
    for i, sample in enumerate(iter_synth_samples(count, seed, family=family)):
        h = sample.truth.hand
        if h.hand_box is None:  # render_pointing_scene only returns frames whose hands show
            raise RuntimeError(f"synthetic sample {i} has no visible pointing hand (no hand box)")
        write_isl_sample(folder, i, sample.frame, h.hand_point, h.direction, h.hand_box,
                         sample_meta(sample), overwrite=overwrite)
        if progress:
            progress(i + 1, len(plan))
    log.info("wrote %d synthetic samples to %s", len(plan), folder)
    return folder
