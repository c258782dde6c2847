"""``deixis synth`` (write a synthetic data set) and ``deixis eval`` (evaluate on one)."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from deixis.cli.common import dumps, register
from deixis.errors import InputError, OutputExistsError

#: the largest data set ``deixis synth`` writes in one go (about 600 KB and 0.3 s a sample)
MAX_SYNTH_COUNT = 100_000


def _write_camera(out: Path, overwrite: bool) -> Path | None:
    """``camera.json`` of a synthetic set: the camera its depth was written with (range encoding)."""
    from deixis.io.cameras import save_camera
    from deixis.io.isl import ISL_CAMERA

    p = out / "camera.json"
    if p.exists():  # written by the sample writer for a camera other than the seed's
        return p if p.is_file() else None
    save_camera(ISL_CAMERA, p)
    return p


def _build_synth(p: argparse.ArgumentParser) -> None:
    p.add_argument("out", type=Path, help="output folder")
    p.add_argument("--count", type=int, default=None,
                   help="frames (default: the seed's mix of 184: 42 close, 116 far, 26 distant)")
    p.add_argument("--seed", type=int, default=0, help="generator seed")
    p.add_argument("--format", dest="fmt", default="isl", choices=["isl"], help="data-set layout")
    p.add_argument("--overwrite", action="store_true", help="replace existing files")
    p.add_argument("--family", default=None,
                   help="wide randomisation: 'wide' or a family (sensor-variant, e.g. realsense_d435-b); "
                        "default: the seed's variations")


def _run_synth(args: argparse.Namespace) -> int:
    from deixis._progress import progress
    from deixis.synth.dataset import band_plan, write_synth_dataset

    if args.count is not None and args.count < 1:
        raise InputError(f"--count must be >= 1, got {args.count}")
    if args.count is not None and args.count > MAX_SYNTH_COUNT:
        raise InputError(f"--count {args.count} is more than {MAX_SYNTH_COUNT:,} samples (about "
                         f"{args.count * 0.6 / 1e6:,.0f} GB and {args.count / 3 / 3600:,.0f} h); write it in parts "
                         f"with different --seed values")
    if args.out.exists() and not args.out.is_dir():
        raise InputError(f"{args.out} exists and is not a folder")
    if (args.out / "annot").exists() and any((args.out / "annot").iterdir()) and not args.overwrite:
        raise OutputExistsError(f"{args.out} already holds a data set; pass --overwrite to replace it")
    plan = band_plan(args.count)
    bar = progress(range(len(plan)), total=len(plan), desc="synth")
    it = iter(bar)

    def tick(done: int, total: int) -> None:
        next(it, None)

    if args.family is not None:
        from deixis.synth.variation import get_family

        get_family(args.family)  # a bad name fails before any frame is rendered
    print(f"writing {len(plan)} samples to {args.out} (about {len(plan) * 0.6:.0f} MB)", flush=True)
    write_synth_dataset(args.out, args.count, args.seed, fmt=args.fmt, overwrite=args.overwrite,
                        progress=tick, family=args.family)
    cam = _write_camera(args.out, args.overwrite)
    counts = {b: plan.count(b) for b in dict.fromkeys(plan)}
    print(f"wrote {len(plan)} samples to {args.out} ({', '.join(f'{n} {b}' for b, n in counts.items())})"
          + (f"; camera {cam} (depth_encoding: range, as the seed layout stores it)" if cam else ""))
    return 0


def _methods_help() -> str:
    from deixis.cli.estimate import _methods_help as text

    return text()


def _build_eval(p: argparse.ArgumentParser) -> None:
    p.add_argument("dir", type=Path, help="data-set folder")
    p.add_argument("--format", dest="fmt", default="isl", choices=["isl"], help="data-set layout")
    p.add_argument("--method", default=None,
                   help=f"direction method: {_methods_help()} (the seed's: plane_sweep, plane_sweep_ref)")
    p.add_argument("--score", default=None, choices=["nearest", "inverse_depth"],
                   help="segment score (default nearest; the reference's: inverse_depth)")
    p.add_argument("--camera", type=Path, default=None, help="camera file overriding the data set's")
    p.add_argument("--param", action="append", default=[], metavar="KEY=VALUE",
                   help="method parameter, e.g. n2=3 (repeatable)")
    p.add_argument("--limit", type=int, default=None, help="only the first N samples")
    p.add_argument("--engine", default=None, choices=["local", "ray"],
                   help="split the samples over a process pool or a Ray cluster (same results)")
    p.add_argument("--workers", type=int, default=None)
    p.add_argument("--boxes", default="truth", choices=["truth", "detector"],
                   help="hand boxes from the annotation (default, as the seed's evaluation) or the detector")
    from deixis.cli.perception import add_detector_args

    add_detector_args(p)
    p.add_argument("--keypoints", default="noisy", choices=["noisy", "truth", "none"],
                   help="2D index keypoints of deixis-written sets: ground truth with simulated detector "
                        "noise (default), exact, or none (depth only)")
    p.add_argument("--sweep", action="store_true", help="also run the seed's Table VII parameter sweep")
    p.add_argument("--json", type=Path, default=None, help="write the full report as JSON")
    p.add_argument("--plots", type=Path, default=None, help="write PNG plots to this folder")
    p.add_argument("--overwrite", action="store_true", help="replace an existing --json file")


def _parse_params(items: list[str]) -> dict[str, object]:
    out: dict[str, object] = {}
    for item in items:
        key, sep, val = item.partition("=")
        if not sep or not key:
            raise InputError(f"--param must be KEY=VALUE, got {item!r}")
        try:
            out[key] = json.loads(val)
        except json.JSONDecodeError:
            out[key] = val
    return out


def _run_eval(args: argparse.Namespace) -> int:
    from deixis.cli.methods import check_method
    from deixis.cli.referencing import _check_writable
    from deixis.evaluation.report import format_direction_report, format_sweep
    from deixis.evaluation.runner import evaluate_isl
    from deixis.evaluation.sweep import sweep_plane_params
    from deixis.io.paths import check_output_file, check_outputs_apart

    if args.json is not None:
        check_output_file(args.json, args.overwrite, "--json")
        _check_writable(args.json)  # now, not after the whole evaluation
    if args.limit is not None and args.limit < 1:
        raise InputError(f"--limit must be >= 1, got {args.limit}")
    if args.workers is not None and args.workers < 1:
        raise InputError(f"--workers must be >= 1, got {args.workers}")
    check_outputs_apart({"--json": args.json, "--plots": args.plots}, {"DIR": args.dir, "--camera": args.camera})
    params = _parse_params(args.param)
    if args.score:
        params["score"] = args.score
    check_method(args.method, params)
    detector = None
    if args.boxes == "detector":
        from deixis.cli.perception import make_detector

        detector = make_detector(args, static=True)
    try:
        rep = evaluate_isl(args.dir, method=args.method, camera=args.camera, method_params=params,
                           limit=args.limit, show_progress=True, detector=detector,
                           engine=args.engine, workers=args.workers, keypoints=args.keypoints)
    finally:
        if detector is not None:
            detector.close()
    print(format_direction_report(rep))
    if args.sweep:
        rows = sweep_plane_params(args.dir, camera=args.camera, limit=args.limit)
        rep["sweep"] = rows
        print("\nparameter sensitivity (plane_sweep, like the seed's Table VII):")
        print(format_sweep(rows))
    if args.plots is not None:
        from deixis.evaluation.plots import plot_direction_report

        for name, path in plot_direction_report(rep, args.plots).items():
            print(f"wrote plot {name}: {path}")
    if args.json is not None:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        rep.pop("rows", None)
        args.json.write_text(dumps(rep) + "\n")
        print(f"wrote {args.json}")
    return 0


register("synth", _run_synth, _build_synth, "write a synthetic RGB-D pointing data set with ground truth")
register("eval", _run_eval, _build_eval, "evaluate 3D pointing directions on a data set")
