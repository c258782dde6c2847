"""``deixis batch INPUTS... --out RESULTS``: many recordings, one results table."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from deixis.cli import one_line, register
from deixis.errors import InputError
from deixis.io.paths import check_outputs_apart


def _build(p: argparse.ArgumentParser) -> None:
    p.add_argument("inputs", nargs="+", help="recordings: image folders, data sets in the seed's layout, ROS bags")
    p.add_argument("--out", required=True, type=Path, help="results folder")
    p.add_argument("--engine", default="local", choices=["local", "ray"],
                   help="local: a process pool; ray: one task per recording on a Ray cluster")
    p.add_argument("--address", default=None, help="Ray cluster address (default RAY_ADDRESS, else a local Ray)")
    p.add_argument("--workers", type=int, default=None, help="processes / CPUs (default: all cores)")
    p.add_argument("--retries", type=int, default=1,
                   help="extra attempts for a recording that failed or whose worker died (bad input is not retried)")
    p.add_argument("--config", type=Path, default=None, help="pipeline YAML (see the README, 'Pipeline configuration')")
    p.add_argument("--scene", type=Path, default=None, help="scene YAML (planes and targets) for every recording; 'example': the shipped one")
    p.add_argument("--detector", default=None, choices=["mediapipe", "onnx", "darknet", "truth"],
                   help="hand/person detector (default: the config's, mediapipe); truth: the data set's boxes")
    p.add_argument("--overwrite", action="store_true", help="replace the outputs of a finished batch")


def _run(args: argparse.Namespace) -> int:
    from dataclasses import asdict

    from deixis._progress import progress
    from deixis.batch import run_batch
    from deixis.io.paths import scene_argument
    from deixis.pipeline import load_config

    args.scene = scene_argument(args.scene)
    if args.workers is not None and args.workers < 1:
        raise InputError(f"--workers must be >= 1, got {args.workers}")
    if args.retries < 0:
        raise InputError(f"--retries must be >= 0, got {args.retries}")
    check_outputs_apart({"--out": args.out}, {**{f"input {s}": s for s in args.inputs},
                                              "--config": args.config, "--scene": args.scene})
    cfg = load_config(args.config)
    if args.detector:
        cfg = cfg.override(detector=args.detector)
    if args.scene is not None:
        from deixis.targets import load_scene

        load_scene(args.scene)  # checked here, once, not in every worker
        cfg = cfg.override(scene=str(args.scene.resolve()))
    d = asdict(cfg)
    d["ray_models"] = list(d["ray_models"])
    bar = iter(progress(range(len(args.inputs)), total=len(args.inputs), desc="batch"))
    summary = run_batch(list(args.inputs), args.out, config=d, engine=args.engine, workers=args.workers,
                        retries=args.retries, address=args.address, overwrite=args.overwrite,
                        progress=lambda done, total: next(bar, None))
    print(f"{summary['inputs']} recording(s), {summary['failed']} failed, {summary['rows']} ray rows in "
          f"{summary['seconds']:.1f} s ({summary['engine']}); wrote {args.out}/results.parquet, results.jsonl, "
          f"episodes.jsonl, summary.json")
    if not summary["complete"]:
        print("stopped by SIGTERM: the outputs hold the recordings that finished", file=sys.stderr)
    for r in summary["recordings"]:
        if r["status"] == "ok":
            print(f"  {r['recording']}: {r['frames']} frames, {r['rays']} rays, {r['episodes']} episodes, {r['seconds']} s")
        else:
            print(f"  {r['recording']}: FAILED: {one_line(r['reason'], 300)}")
    if not summary["complete"]:
        return 143
    return 0 if not summary["failed"] else 1


register("batch", _run, _build, "process many recordings (local process pool or Ray) into one results table")
