"""Memory and latency over a long run: 10,000 (or, for the soak, 54,000) synthetic frames.

A 100-frame synthetic sequence (a person pointing at panels, the generator's boxes as
detections) is rendered once and replayed with increasing timestamps, so the run measures the
pipeline (tracks, episodes, events) rather than the renderer. Peak resident memory (ru_maxrss)
and the Python heap (tracemalloc) are reported at 1,000 frames and at the end, with the per-frame
pipeline latency (median and p99) over the first and the last 1,000 frames.

Run: python benchmarks/bench_memory.py [--frames 10000]   (the 30-minute soak: --frames 54000)
"""

from __future__ import annotations

import argparse
import resource
import time
import tracemalloc
from dataclasses import replace

from _common import machine
from deixis.frame import RGBDFrame
from deixis.pipeline import Pipeline, PipelineConfig
from deixis.sources.synthetic import SyntheticSequenceSource, demo_scene


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=10_000)
    args = ap.parse_args()
    print(f"machine: {machine()}")
    loop = list(SyntheticSequenceSource(demo_scene(), frames=100))

    def replay():
        for k in range(args.frames):
            it = loop[k % len(loop)]
            t = k / 30.0
            f = it.frame
            yield replace(it, index=k, timestamp=t, frame=RGBDFrame(f.color, f.depth, f.camera, t, str(k)))

    cfg = PipelineConfig(detector="truth", gesture="truth", ray_models=("fused", "hand_geometry", "shoulder_wrist"))
    tracemalloc.start()
    marks = {}
    t0 = time.perf_counter()
    events = 0
    lat: list[float] = []
    with Pipeline(cfg) as p:
        for n, res in enumerate(p.run(replay()), start=1):
            events += len(res.events)
            if res.frame is not None:
                lat.append(res.timing_ms.get("total", 0.0))
            if n in (1_000, args.frames):
                cur, peak = tracemalloc.get_traced_memory()
                marks[n] = (resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, cur / 2**20, peak / 2**20,
                            len(p.episodes))
    dt = time.perf_counter() - t0
    print(f"{args.frames} frames in {dt:.0f} s ({args.frames / dt:.0f} frames/s), {events} events")
    print(f"{'frames':>8}{'peak RSS MB':>13}{'heap now MB':>13}{'heap peak MB':>14}{'trackers':>10}")
    for n, (rss, cur, peak, tr) in marks.items():
        print(f"{n:>8}{rss:>13.1f}{cur:>13.1f}{peak:>14.1f}{tr:>10}")
    import numpy as np

    for name, part in (("first 1000", lat[:1000]), ("last 1000", lat[-1000:])):
        a = np.array(part)
        print(f"latency {name:<11} median {np.median(a):.2f} ms, p99 {np.percentile(a, 99):.2f} ms")


if __name__ == "__main__":
    main()
