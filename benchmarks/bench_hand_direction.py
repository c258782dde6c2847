"""Time of 3D hand segmentation plus direction for one hand in a 640x480 frame.

Renders a one-finger hand at 0.5, 1.5, 2.5 and 4 m with the synthetic generator (Kinect noise),
takes its ground-truth box (realistic size: the visible hand plus 10%) and, for ``keypoint_refined``
(the default), its 2D index keypoints with simulated detector noise, and times ``segment_box`` +
``estimate_direction`` on one core. Prints the median of 7 runs of 50 calls (CPU time of the
process, one thread); with ``--runs N`` the whole measurement N times and the median of each
figure; ``--write-readme`` puts the table in README.md's ``bench_hand_direction`` block.

Run: python benchmarks/bench_hand_direction.py [--method keypoint_refined|keypoint_line|distal_line|plane_sweep|pca]
     [--runs 3] [--write-readme]
"""

from __future__ import annotations

import argparse
import os

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import statistics  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import cv2  # noqa: E402
import numpy as np  # noqa: E402

from _common import machine, median_ms, write_blocks  # noqa: E402
from deixis.direction import estimate_direction  # noqa: E402
from deixis.evaluation.factors import simulate_detector_keypoints  # noqa: E402
from deixis.segment import segment_box  # noqa: E402
from deixis.synth import render_pointing_scene  # noqa: E402

DISTANCES_M = (0.5, 1.5, 2.5, 4.0)


def measure(method: str, repeat: int) -> list[tuple[float, str, int, float, float, float]]:
    """(distance, box, points, segment ms, direction ms, total ms) per hand distance."""
    out = []
    for dist in DISTANCES_M:
        s = render_pointing_scene(seed=100, hand_distance_m=dist, form="one_finger")
        box = s.truth.hand_box
        depth, intr = s.frame.depth, s.frame.camera.intrinsics
        seg = segment_box(depth, intr, box)
        h = s.truth.hand
        kp_px = s.truth.people[h.person].keypoints_px
        mcp, tip = simulate_detector_keypoints(kp_px[f"{h.arm}_index_mcp"], kp_px[f"{h.arm}_index_tip"],
                                               np.random.default_rng(1), outlier_p=0.0)
        ctx = {"index_mcp_px": mcp, "index_tip_px": tip, "intrinsics": intr}

        def direction(sg=seg):
            return estimate_direction(sg.points_cam, method=method, pixels_uv=sg.pixels_uv, **ctx)

        t_seg, _ = median_ms(lambda: segment_box(depth, intr, box), repeat, 50, time.process_time)
        t_dir, _ = median_ms(direction, repeat, 50, time.process_time)
        t_all, _ = median_ms(lambda: direction(segment_box(depth, intr, box)), repeat, 50, time.process_time)
        out.append((dist, f"{box.width}x{box.height}", len(seg.points_cam), t_seg, t_dir, t_all))
    return out


def main() -> None:
    cv2.setNumThreads(1)  # one core: OpenCV's pool (connected components) would add threads
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--method", default="keypoint_refined")
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--runs", type=int, default=1, help="whole measurements; the median of each figure")
    ap.add_argument("--write-readme", action="store_true")
    args = ap.parse_args()
    print(f"machine: {machine()}")
    print(f"method: {args.method}; median of {args.repeat} runs x 50 calls, one thread")
    load0 = os.getloadavg()[0]
    runs = [measure(args.method, args.repeat) for _ in range(args.runs)]
    print(f"{'distance':>9} {'box':>9} {'points':>7} {'segment ms':>11} {'direction ms':>13} {'total ms':>9}")
    rows = []
    for k, (dist, box, n, *_) in enumerate(runs[0]):
        seg, dirn, tot = (statistics.median(r[k][j] for r in runs) for j in (3, 4, 5))
        rows.append((dist, box, n, seg, dirn, tot))
        print(f"{dist:>8.1f}m {box:>9} {n:>7} {seg:>11.3f} {dirn:>13.3f} {tot:>9.3f}")
    if args.write_readme:
        lines = [f"`{args.method}`: median of {args.runs} run(s) of the script, each the median of "
                 f"{args.repeat} runs of 50 calls, CPU time of one thread ({machine()}; load "
                 f"{load0:.1f} when started, {os.getloadavg()[0]:.1f} at the end)", "",
                 "| hand distance | box (px) | points | segment (ms) | direction (ms) | **total (ms)** |",
                 "|---|---|---|---|---|---|"]
        lines += [f"| {d:.1f} m | {b.replace('x', '×')} | {n} | {sg:.2f} | {dr:.2f} | **{t:.2f}** |"
                  for d, b, n, sg, dr, t in rows]
        write_blocks(Path(__file__).resolve().parents[1] / "README.md", "bench_hand_direction",
                     {args.method: "\n".join(lines)})


if __name__ == "__main__":
    main()
