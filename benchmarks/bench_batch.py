"""The same batch on the local process pool and on a local Ray instance (2 CPUs).

Six recordings in the seed's layout (synthetic, 12 frames each) through the pipeline with
their annotated boxes; the wall time of ``run_batch`` per engine (Ray's includes starting the
local instance) and whether the results are identical.

Run: python benchmarks/bench_batch.py
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

from _common import machine
from deixis.batch import run_batch
from deixis.synth.dataset import write_synth_dataset


def main() -> None:
    print(f"machine: {machine()}")
    root = Path(tempfile.mkdtemp())
    inputs = []
    for i in range(6):
        write_synth_dataset(root / f"r{i}", count=12, seed=100 + i)
        inputs.append(str(root / f"r{i}"))
    cfg = {"detector": "truth", "gesture": "truth", "ray_models": ["hand_geometry"]}
    times = {}
    for engine in ("local", "ray"):
        t0 = time.perf_counter()
        run_batch(inputs, root / f"out_{engine}", config=cfg, engine=engine, workers=2)
        times[engine] = time.perf_counter() - t0
    same = (root / "out_local" / "results.jsonl").read_text() == (root / "out_ray" / "results.jsonl").read_text()
    for e, t in times.items():
        print(f"{e:<6} {t:6.1f} s for 6 recordings x 12 frames")
    print(f"identical results: {same}")


if __name__ == "__main__":
    main()
