"""Train the ``keypoint_refined`` model on the tuning family only, settings by cross-validation.

Rows: ``keypoint_line`` on ``kinect_v1-a`` (the tuning family) frames of the training seeds
(1-10 by default: never the benchmark's seed 20261214 nor the sigma seeds 11 and 12), two
simulated detector-keypoint draws per frame. Settings (hidden units, weight decay) are chosen
by the mean axis error out of fold, the folds grouping whole seeds (captures). The chosen
setting is refitted on every training row and written to ``deixis/direction/refine_model.json``.
No held-out family is read. About 10 minutes of row collection on 2 loaded cores (cached with
``--rows``), then under a minute of training.

Run: nice -n 10 python benchmarks/train_direction_refine.py [--rows /tmp/deixis-refine-rows.pkl]
"""

from __future__ import annotations

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse  # noqa: E402
import json  # noqa: E402
import pickle  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from _common import machine  # noqa: E402
from deixis.direction.refine import MODEL_PATH  # noqa: E402
from deixis.synth.variation import TUNING_FAMILIES  # noqa: E402
from deixis.training.direction_refine import (  # noqa: E402
    collect_rows,
    cross_validate,
    fit_refine_model,
    training_arrays,
)

GRID = [(h, wd) for h in (32, 64, 128) for wd in (0.003, 0.01, 0.03)]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", default="1-10", help="training seeds of the tuning family, e.g. 1-10")
    ap.add_argument("--draws", type=int, default=2, help="keypoint-noise draws per frame")
    ap.add_argument("--folds", type=int, default=5)
    ap.add_argument("--epochs", type=int, default=800)
    ap.add_argument("--rows", type=Path, default=Path("/tmp/deixis-refine-rows.pkl"),
                    help="cache of the collected rows (read when present)")
    ap.add_argument("--out", type=Path, default=MODEL_PATH)
    args = ap.parse_args()
    lo, _, hi = args.seeds.partition("-")
    seeds = list(range(int(lo), int(hi or lo) + 1))
    print(f"machine: {machine()}")
    t0 = time.perf_counter()
    if args.rows.exists():
        rows = pickle.loads(args.rows.read_bytes())
        rows = [r for r in rows if r["seed"] in seeds]
    else:
        rows = collect_rows(TUNING_FAMILIES[0], seeds, draws=args.draws)
        args.rows.write_bytes(pickle.dumps(rows))
    x, y, g, kept = training_arrays(rows)
    print(f"{len(kept)} rows from {TUNING_FAMILIES[0]} seeds {seeds} ({time.perf_counter() - t0:.0f} s)")
    print("\n| hidden | weight decay | out-of-fold mean axis err | ≤20° |")
    print("|---|---|---|---|")
    best = None
    for hidden, wd in GRID:
        cv = cross_validate(x, y, g, kept, folds=args.folds, hidden=hidden, weight_decay=wd, epochs=args.epochs)
        print(f"| {hidden} | {wd} | {cv['base_mean_deg']:.2f}° -> {cv['mean_deg']:.2f}° | "
              f"{100 * cv['base_within_20']:.1f}% -> {100 * cv['within_20']:.1f}% |", flush=True)
        if best is None or cv["mean_deg"] < best[0]:
            best = (cv["mean_deg"], hidden, wd, cv["base_mean_deg"])
    assert best is not None
    _, hidden, wd, base = best
    model = fit_refine_model(x, y, hidden=hidden, weight_decay=wd, epochs=args.epochs,
                             meta={"family": TUNING_FAMILIES[0], "seeds": seeds, "draws": args.draws,
                                   "cv_mean_axis_error_deg": round(best[0], 3),
                                   "cv_keypoint_line_deg": round(base, 3)})
    args.out.write_text(json.dumps(model.to_json(), separators=(",", ":")) + "\n")
    print(f"\nchosen: hidden {hidden}, weight decay {wd} (out of fold {base:.2f}° -> {best[0]:.2f}°); "
          f"wrote {args.out} ({args.out.stat().st_size} bytes; {time.perf_counter() - t0:.0f} s in all)")
    print("train |correction| mean (deg): " + ", ".join(f"{v:.2f}" for v in np.abs(model.predict(x)).mean(axis=0)))


if __name__ == "__main__":
    main()
