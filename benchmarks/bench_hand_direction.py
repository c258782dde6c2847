"""Time of 3D hand segmentation plus direction for one hand in a 640x480 frame.

Renders a one-finger hand at 0.5, 1.5, 2.5 and 4 m with the synthetic generator (Kinect noise),
takes its ground-truth box (realistic size: the visible hand plus 10%) and, for ``keypoint_refined``
(the default), its 2D index keypoints with simulated detector noise, and times ``segment_box`` +
``estimate_direction`` on one core. Prints the median of 7 runs of 50 calls (CPU time of the
process, one thread).

Run: python benchmarks/bench_hand_direction.py [--method keypoint_refined|keypoint_line|distal_line|plane_sweep|pca]
"""

from __future__ import annotations

import argparse
import os

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import time  # noqa: E402

import cv2  # noqa: E402
import numpy as np  # noqa: E402

from _common import machine, median_ms  # noqa: E402
from deixis.direction import estimate_direction  # noqa: E402
from deixis.evaluation.factors import simulate_detector_keypoints  # noqa: E402
from deixis.segment import segment_box  # noqa: E402
from deixis.synth import render_pointing_scene  # noqa: E402


def main() -> None:
    cv2.setNumThreads(1)  # one core: OpenCV's pool (connected components) would add threads
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--method", default="keypoint_refined")
    ap.add_argument("--repeat", type=int, default=7)
    args = ap.parse_args()
    print(f"machine: {machine()}")
    print(f"method: {args.method}; median of {args.repeat} runs x 50 calls, one thread")
    print(f"{'distance':>9} {'box':>9} {'points':>7} {'segment ms':>11} {'direction ms':>13} {'total ms':>9}")
    for dist in (0.5, 1.5, 2.5, 4.0):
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
            return estimate_direction(sg.points_cam, method=args.method, pixels_uv=sg.pixels_uv, **ctx)

        t_seg, _ = median_ms(lambda: segment_box(depth, intr, box), args.repeat, 50, time.process_time)
        t_dir, _ = median_ms(direction, args.repeat, 50, time.process_time)
        t_all, _ = median_ms(lambda: direction(segment_box(depth, intr, box)), args.repeat, 50, time.process_time)
        print(f"{dist:>8.1f}m {box.width:>4}x{box.height:<4} {len(seg.points_cam):>7} "
              f"{t_seg:>11.3f} {t_dir:>13.3f} {t_all:>9.3f}")


if __name__ == "__main__":
    main()
