"""Several people at once: 4 people, each pointing with both hands in turn, through the pipeline.

The frames are rendered first (the generator is not what is measured), then streamed through the
pipeline with the generator's boxes and keypoints as detections (MediaPipe finds no people in
the renders), with hand-geometry, shoulder-wrist and fused rays and the demo scene. Reported:
frames per second of the pipeline, per-stage medians, and the tracks and episodes it kept.

Run: python benchmarks/bench_multi_person.py [--frames 150]
"""

from __future__ import annotations

import argparse
import statistics
import time

from _common import machine
from deixis.pipeline import Pipeline, PipelineConfig
from deixis.sources.synthetic import SyntheticSequenceSource, demo_scene


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=150)
    args = ap.parse_args()
    print(f"machine: {machine()}")
    src = SyntheticSequenceSource(demo_scene(), frames=args.frames, people=[(2.4, 1.3), (2.6, 0.45), (2.5, -0.45), (2.4, -1.3)],
                                  both_hands=True, camera_xy=(-1.2, 0.0), gesture_frames=30, rest_frames=5)
    t0 = time.perf_counter()
    items = list(src)
    print(f"rendered {len(items)} frames with 4 people in {time.perf_counter() - t0:.1f} s (not counted below)")
    cfg = PipelineConfig(detector="truth", gesture="truth", ray_models=("fused", "hand_geometry", "shoulder_wrist"))
    stages: dict[str, list[float]] = {}
    arms, episodes, hands = set(), [], 0
    with Pipeline(cfg, scene=demo_scene()) as p:
        t0 = time.perf_counter()
        for res in p.run(items):
            if res.frame is None:
                continue
            hands += len(res.hands)
            for k, v in res.timing_ms.items():
                stages.setdefault(k, []).append(v)
            arms |= {(r.person, r.arm) for r in res.rays}
            episodes += [e for e in res.events if e.kind == "episode_ended"]
        wall = time.perf_counter() - t0
    print(f"{len(items)} frames in {wall:.2f} s: {len(items) / wall:.1f} frames/s; {hands / len(items):.1f} hands per frame")
    print("per stage (median ms): " + ", ".join(f"{k} {statistics.median(v):.2f}" for k, v in stages.items()
                                              if not k.startswith("detect_")))
    print(f"tracks with pointing arms: {sorted(arms)}; {len(episodes)} episodes ended "
          f"(schedule: {len(src.gestures)} gestures)")


if __name__ == "__main__":
    main()
