"""Direction accuracy on a freshly generated synthetic set of the seed's mix (184 frames).

Generates the set with ``--seed`` (default 20261214, used by no test), then evaluates every
direction method with the default segment score (``nearest``) and, for the seed's methods,
with the reference implementation's score (``inverse_depth``) and sign rule (``human``).
Prints the seed-style tables; ``--json`` writes everything.

Run: python benchmarks/bench_accuracy.py [--seed S] [--out DIR] [--json FILE]
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

from _common import machine
from deixis.evaluation import evaluate_isl
from deixis.evaluation.report import format_direction_report
from deixis.synth.dataset import write_synth_dataset

CONFIGS = [
    ("pca (baseline)", "pca", {"score": "nearest"}),
    ("plane_sweep, seed's segmentation and sign", "plane_sweep", {"score": "inverse_depth", "sign": "human"}),
    ("plane_sweep_ref, seed's segmentation and sign", "plane_sweep_ref", {"score": "inverse_depth", "sign": "human"}),
    ("plane_sweep", "plane_sweep", {"score": "nearest"}),
    ("plane_sweep_ref", "plane_sweep_ref", {"score": "nearest"}),
    ("distal_line (default)", "distal_line", {"score": "nearest"}),
]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=20261214)
    ap.add_argument("--out", type=Path, default=None, help="where to write the data set")
    ap.add_argument("--json", type=Path, default=None)
    ap.add_argument("--full", action="store_true", help="print the full report of the default method")
    args = ap.parse_args()
    print(f"machine: {machine()}")
    out = args.out or Path(tempfile.mkdtemp(prefix="deixis-acc-"))
    t0 = time.perf_counter()
    write_synth_dataset(out, seed=args.seed, overwrite=True)
    print(f"generated 184 frames (seed {args.seed}) in {time.perf_counter() - t0:.1f} s at {out}\n")
    head = (f"{'configuration':<48}{'axis err':>9}{'@10':>7}{'@15':>7}{'@20':>7}{'signed err':>11}"
            f"{'s@20':>7}{'close':>7}{'far':>7}{'distant':>8}{'ms':>7}")
    print(head)
    results = {}
    for name, method, params in CONFIGS:
        rep = evaluate_isl(out, method=method, method_params=params)
        results[name] = {k: rep[k] for k in ("count", "failed", "mean_axis_error_deg", "mean_error_deg",
                                             "accuracy_axis", "accuracy", "per_band", "per_form",
                                             "timing_ms", "mean_axis_error_within_deg")}
        a = rep["accuracy_axis"]
        pb = rep["per_band"]
        print(f"{name:<48}{rep['mean_axis_error_deg']:>8.2f}°{100 * a['10']:>6.1f}%{100 * a['15']:>6.1f}%"
              f"{100 * a['20']:>6.1f}%{rep['mean_error_deg']:>10.2f}°{100 * rep['accuracy']['20']:>6.1f}%"
              f"{pb['close']['mean_axis_error_deg']:>6.1f}°{pb['far']['mean_axis_error_deg']:>6.1f}°"
              f"{pb['distant']['mean_axis_error_deg']:>7.1f}°{rep['timing_ms']['median']:>7.2f}")
        if args.full and method == "distal_line":
            full = rep
    if args.full:
        print("\n" + format_direction_report(full))
    if args.json:
        args.json.write_text(json.dumps({"seed": args.seed, "results": results}, indent=1))
        print(f"\nwrote {args.json}")


if __name__ == "__main__":
    main()
