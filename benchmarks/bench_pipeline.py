"""The full pipeline on a 300-frame recorded sequence at 640x480 with the MediaPipe detectors.

The recording: the real hand video (tfjs asl_hand, ../shared/data or $DEIXIS_SAMPLE_DATA),
frames 0-299 letterboxed to 640x480 with depth built from its reference 3D landmarks
(tests/hybrid.py), written as an image folder (colour PNG, 16-bit depth PNG, camera.json,
timestamps.txt) and read back with ImageFolderSource, as a user's recording would be. The
pipeline runs in video mode with hands and pose (two threads), landmark gestures, hand-geometry
rays and a scene; reported: frames per second end to end (reading included) and per-stage
latency (median, p99).

Run: python benchmarks/bench_pipeline.py [--frames 300]
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
import warnings
from pathlib import Path

import cv2
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
warnings.filterwarnings("ignore")

from tests.hybrid import hybrid_frames  # noqa: E402

from _common import machine  # noqa: E402
from bench_detection import to_640x480  # noqa: E402
from deixis.camera import save_camera  # noqa: E402
from deixis.perception.mediapipe_backend import MediaPipeDetector  # noqa: E402
from deixis.pipeline import Pipeline, PipelineConfig  # noqa: E402
from deixis.sources.base import prefetch  # noqa: E402
from deixis.sources.files import ImageFolderSource  # noqa: E402


def write_recording(folder: Path, tf: Path, n: int) -> None:
    (folder / "color").mkdir(parents=True)
    (folder / "depth").mkdir()
    lines = []
    for i, (f0, _) in enumerate(hybrid_frames(tf, n)):
        f = to_640x480(f0)
        cv2.imwrite(str(folder / "color" / f"{i:05d}.png"), cv2.cvtColor(f.color, cv2.COLOR_RGB2BGR))
        cv2.imwrite(str(folder / "depth" / f"{i:05d}.png"), np.round(f.depth * 1000).astype(np.uint16))
        lines.append(f"{i:05d} {i / 25.0:.4f}")
        if i == 0:
            save_camera(f.camera, folder / "camera.json")
    (folder / "timestamps.txt").write_text("\n".join(lines) + "\n")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=300)
    ap.add_argument("--pose-every", type=int, default=1, help="run the pose model every N frames")
    args = ap.parse_args()
    data = Path(os.environ.get("DEIXIS_SAMPLE_DATA", Path(__file__).resolve().parents[2] / "shared" / "data"))
    print(f"machine: {machine()}")
    print(f"hands every frame, pose every {args.pose_every} frame(s), hands and pose in two threads")
    with tempfile.TemporaryDirectory() as tmp:
        rec = Path(tmp) / "rec"
        t0 = time.perf_counter()
        write_recording(rec, data / "tfjs-hands-pose", args.frames)
        print(f"wrote a {args.frames}-frame 640x480 recording in {time.perf_counter() - t0:.1f} s")
        det = MediaPipeDetector(static_image_mode=False, pose=True, concurrent=True, pose_every=args.pose_every)
        cfg = PipelineConfig(ray_models=("hand_geometry",), heartbeat_every=1)
        stages: dict[str, list[float]] = {}
        n = pointing = 0
        with Pipeline(cfg, detector=det) as pipe:
            src = ImageFolderSource(rec)
            t0 = time.perf_counter()
            for res in pipe.run(prefetch(iter(src))):
                if res.frame is None:
                    continue
                n += 1
                pointing += bool(res.rays)
                for k, v in res.timing_ms.items():
                    stages.setdefault(k, []).append(v)
            wall = time.perf_counter() - t0
    print(f"\n{n} frames in {wall:.1f} s: {n / wall:.1f} frames/s end to end (reading PNGs included); "
          f"{pointing} frames with a pointing ray\n")
    print(f"{'stage':<12}{'median ms':>11}{'p99 ms':>9}")
    for k, v in stages.items():
        if k.startswith("detect_"):
            continue
        a = np.array(v)
        print(f"{k:<12}{statistics.median(v):>11.2f}{np.percentile(a, 99):>9.2f}")


if __name__ == "__main__":
    main()
