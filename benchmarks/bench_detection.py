"""Detection and end-to-end frame time at 640x480 on this machine (MediaPipe, embedded default).

Frames: the real hand video (tfjs asl_hand, from ../shared/data or $DEIXIS_SAMPLE_DATA),
letterboxed to 640x480, with a depth image made from its reference 3D landmarks (see
tests/hybrid.py) so the 3D stage has real work. Video mode (tracking), as a live stream runs.
Reports the median over 20 frames (after 5 warm-up frames) of:

- hands only; pose only; hands + pose one after the other; hands + pose in two threads;
- the end-to-end frame: detect (hands + pose) + classify + 3D segment + direction.

Run: python benchmarks/bench_detection.py
"""

from __future__ import annotations

import os
import statistics
import sys
import time
import warnings
from pathlib import Path

import cv2
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
warnings.filterwarnings("ignore")

from tests.hybrid import hybrid_frame  # noqa: E402

from _common import machine  # noqa: E402
from deixis.camera import Camera, Intrinsics  # noqa: E402
from deixis.frame import RGBDFrame  # noqa: E402
from deixis.perception.mediapipe_backend import MediaPipeDetector  # noqa: E402
from deixis.pointing import find_pointing_hands  # noqa: E402


def to_640x480(frame: RGBDFrame) -> RGBDFrame:
    h, w = frame.shape
    s = 480 / h
    nw = int(round(w * s))
    color = cv2.resize(frame.color, (nw, 480), interpolation=cv2.INTER_AREA)
    depth = cv2.resize(frame.depth, (nw, 480), interpolation=cv2.INTER_NEAREST)
    x0 = (640 - nw) // 2
    c = np.full((480, 640, 3), 200, np.uint8)
    d = np.full((480, 640), 2.5, np.float32)
    c[:, x0 : x0 + nw] = color
    d[:, x0 : x0 + nw] = depth
    i = frame.camera.intrinsics
    intr = Intrinsics(i.fx * s, i.fy * s, i.cx * s + x0, i.cy * s, 640, 480)
    return RGBDFrame(c, d, Camera(intr))


def main() -> None:
    data = Path(os.environ.get("DEIXIS_SAMPLE_DATA", Path(__file__).resolve().parents[2] / "shared" / "data"))
    tf = data / "tfjs-hands-pose"
    print(f"machine: {machine()}")
    frames = [to_640x480(hybrid_frame(tf, i)[0]) for i in range(12, 37)]
    print(f"{len(frames)} real frames (tfjs asl_hand 12-36) at 640x480, video mode, median of 20 after 5 warm-up\n")

    def run(det: MediaPipeDetector, fn) -> float:
        ts = []
        for k, f in enumerate(frames):
            t0 = time.perf_counter()
            fn(det, f)
            if k >= 5:
                ts.append((time.perf_counter() - t0) * 1e3)
        return statistics.median(ts)

    rows = []
    with MediaPipeDetector(pose=False) as d:
        rows.append(("hands only", run(d, lambda det, f: det.detect(f.color))))
    with MediaPipeDetector(max_hands=1) as d:
        rows.append(("pose only", run(d, lambda det, f: det._run_pose(f.color))))
    with MediaPipeDetector() as d:
        rows.append(("hands + pose, sequential", run(d, lambda det, f: det.detect(f.color))))
    with MediaPipeDetector(concurrent=True) as d:
        rows.append(("hands + pose, two threads", run(d, lambda det, f: det.detect(f.color))))
        rows.append(("end to end (detect 2 threads + classify + 3D + direction)",
                     run(d, lambda det, f: find_pointing_hands(f, det))))
    with MediaPipeDetector(pose=False) as d:
        rows.append(("end to end, hands only (no pose)", run(d, lambda det, f: find_pointing_hands(f, det))))
    for name, ms in rows:
        print(f"{name:<62}{ms:8.1f} ms  {1000 / ms:6.1f} frames/s")


if __name__ == "__main__":
    main()
