"""Rendering speed of the synthetic generator: 640x480 frames per second on one core.

Times ``deixis.synth.render`` (ray casting, Kinect-like sensor artefacts, shading, ground
truth) on 30 pre-sampled scenes of the seed's mix; prints the median of 5 passes. Then the same
for 12 scenes of each wide-randomisation family (the three sensor models), median of 3 passes.

Run: python benchmarks/bench_synth.py
"""

from __future__ import annotations

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import statistics
import time

import numpy as np

from _common import machine
from deixis.synth import render, sample_scene
from deixis.synth.dataset import band_plan
from deixis.synth.variation import FAMILIES


def _passes(specs: list, n: int) -> list[float]:
    """The median render time per frame (s) of each of ``n`` passes over ``specs``."""
    out = []
    for _ in range(n):
        ts = []
        for s in specs:
            t0 = time.perf_counter()
            render(s)
            ts.append(time.perf_counter() - t0)
        out.append(statistics.median(ts))
    return out


def main() -> None:
    print(f"machine: {machine()}")
    plan = band_plan(30)
    specs = [sample_scene(np.random.default_rng([7, i]), band=b) for i, b in enumerate(plan)]
    for s in specs[:3]:
        render(s)
    passes = _passes(specs, 5)
    med = statistics.median(passes)
    print(f"render 640x480 with noise and ground truth: median {1e3 * med:.1f} ms per frame "
          f"= {1 / med:.1f} frames/s (passes: {', '.join(f'{1e3 * p:.1f}' for p in passes)} ms)")
    noiseless = []
    for s in specs:
        t0 = time.perf_counter()
        render(s, noise=False)
        noiseless.append(time.perf_counter() - t0)
    print(f"without sensor artefacts: median {1e3 * statistics.median(noiseless):.1f} ms per frame")
    for fam in FAMILIES:
        fspecs = [sample_scene(np.random.default_rng([8, i]), band=b, variation=fam)
                  for i, b in enumerate(band_plan(12))]
        print(f"family {fam}: median {1e3 * statistics.median(_passes(fspecs, 3)):.1f} ms per frame")


if __name__ == "__main__":
    main()
