"""``deixis demo``: the main job on the embedded default (no camera, no downloads)."""

from __future__ import annotations

import argparse
from pathlib import Path

from deixis.cli import dumps, register


def _build(p: argparse.ArgumentParser) -> None:
    p.add_argument("--out", type=Path, default=Path("deixis-demo"), help="output folder")
    p.add_argument("--frames", type=int, default=12, help="synthetic frames to render")
    p.add_argument("--seed", type=int, default=2024)
    p.add_argument("--method", default=None, help="direction method")
    p.add_argument("--json", action="store_true", help="print the report as JSON")


def _run(args: argparse.Namespace) -> int:
    from deixis.demo import run_demo

    if args.frames < 1:
        raise ValueError(f"--frames must be >= 1, got {args.frames}")
    report = run_demo(args.out, frames=args.frames, seed=args.seed, method=args.method)
    if args.json:
        print(dumps({"rows": report.rows, "summary": report.summary,
                     "files": {k: str(v) for k, v in report.files.items()}}))
        return 0
    print(f"{'frame':>5} {'band':>8} {'form':>10} {'dist m':>7} {'status':>7} {'axis err':>9} {'bound':>7} {'ms':>7}")
    for r in report.rows:
        if r["status"] == "ok":
            print(f"{r['frame']:>5} {r['band']:>8} {r['form']:>10} {r['distance_m']:>7.2f} {'ok':>7} "
                  f"{r['axis_error_deg']:>8.1f}° {r['bound_deg']:>6.1f}° {r['time_ms']:>7.2f}")
        else:
            print(f"{r['frame']:>5} {r['band']:>8} {r['form']:>10} {r['distance_m']:>7.2f} "
                  f"{'failed':>7}  {r['reason']}")
    s = report.summary
    print(f"\n{s['estimated']}/{s['frames']} hands estimated; mean axis error "
          f"{s['mean_axis_error_deg']}°, median {s['median_axis_error_deg']}°, "
          f"{100 * (s['within_20_deg'] or 0):.0f}% within 20°; median {s['median_time_ms']} ms per hand; "
          f"{s['wall_time_s']} s in all")
    for name, path in report.files.items():
        print(f"wrote {name}: {path}")
    return 0


register("demo", _run, _build, "render a synthetic pointing scene and run deixis on it (no camera needed)")
