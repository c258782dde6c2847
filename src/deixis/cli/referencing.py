"""``deixis targets`` (skeleton JSONL -> pointing episodes -> targets), ``deixis calibrate``
and ``deixis experiment e1|e2``."""

from __future__ import annotations

import argparse
from pathlib import Path

from deixis.cli.common import dumps, register
from deixis.errors import InputError

RAY_CHOICES = ["shoulder_wrist", "elbow_wrist", "head_wrist", "eye_fingertip", "wrist_fingertip"]


def _check_out(path: Path, overwrite: bool, inputs: dict[str, Path | None] | None = None) -> None:
    from deixis.io.paths import check_output_file, check_outputs_apart

    check_outputs_apart({"--out": path}, inputs or {})
    check_output_file(path, overwrite, "--out")


def _check_writable(path: Path) -> None:
    """Fail now, not after a long run, when ``path``'s folder cannot be written."""
    import os

    folder = path.parent if str(path.parent) else Path(".")
    probe = folder
    while not probe.exists() and probe != probe.parent:
        probe = probe.parent
    if not probe.is_dir() or not os.access(probe, os.W_OK | os.X_OK):
        raise InputError(f"{path}: the folder {probe} cannot be written")


def _build_targets(p: argparse.ArgumentParser) -> None:
    p.add_argument("--keypoints", required=True, type=Path, help="3D skeletons, JSON Lines (world frame, m)")
    p.add_argument("--scene", required=True, type=Path, help="scene YAML (planes and targets)")
    p.add_argument("--ray-model", default="shoulder_wrist", choices=RAY_CHOICES)
    p.add_argument("--calibration", type=Path, default=None, help="calibration profiles (JSON)")
    p.add_argument("--max-elbow-angle", type=float, default=30.0, help="pointing if the elbow angle is below (deg)")
    p.add_argument("--out", required=True, type=Path, help="episodes, JSON Lines")
    p.add_argument("--overwrite", action="store_true")


def _run_targets(args: argparse.Namespace) -> int:
    from deixis.io.profiles import load_profiles
    from deixis.io.scenes import load_scene
    from deixis.io.skeletons import read_skeleton_jsonl
    from deixis.outputs.records import episode_result_to_json
    from deixis.referencing import reference_episodes

    _check_out(args.out, args.overwrite, {"--keypoints": args.keypoints, "--scene": args.scene,
                                          "--calibration": args.calibration})
    if not (0 < args.max_elbow_angle <= 180):
        raise InputError(f"--max-elbow-angle must be in (0, 180] degrees, got {args.max_elbow_angle}")
    scene = load_scene(args.scene)
    profiles = load_profiles(args.calibration) if args.calibration else None
    eps = reference_episodes(read_skeleton_jsonl(args.keypoints), scene, ray_model=args.ray_model,
                             profiles=profiles, max_elbow_angle_deg=args.max_elbow_angle)
    with args.out.open("w", encoding="utf-8") as fh:
        for e in eps:
            fh.write(dumps(episode_result_to_json(e)) + "\n")
            fh.flush()
    hits = sum(e.target is not None for e in eps)
    print(f"{len(eps)} pointing episode(s), {hits} with a target; wrote {args.out}")
    for e in eps:
        dev = f", {e.deviation_m:.2f} m from {e.true_target}" if e.deviation_m is not None else ""
        print(f"  person {e.person} {e.arm} {e.t_start:.2f}-{e.t_end:.2f} s -> {e.target} on {e.plane}{dev}")
    return 0


def _build_calibrate(p: argparse.ArgumentParser) -> None:
    p.add_argument("--keypoints", required=True, type=Path,
                   help="3D skeletons of a calibration session (each person with its true 'target')")
    p.add_argument("--scene", required=True, type=Path)
    p.add_argument("--ray-model", default="shoulder_wrist", choices=RAY_CHOICES)
    p.add_argument("--model", default="per_axis", choices=["per_axis", "affine"], help="regression per plane")
    p.add_argument("--out", required=True, type=Path, help="profiles (JSON), keyed by user or person id")
    p.add_argument("--overwrite", action="store_true")


def _run_calibrate(args: argparse.Namespace) -> int:
    from deixis.io.profiles import save_profiles
    from deixis.io.scenes import load_scene
    from deixis.io.skeletons import read_skeleton_jsonl
    from deixis.referencing import calibrate_from_episodes, reference_episodes

    _check_out(args.out, args.overwrite, {"--keypoints": args.keypoints, "--scene": args.scene})
    scene = load_scene(args.scene)
    eps = reference_episodes(read_skeleton_jsonl(args.keypoints), scene, ray_model=args.ray_model)
    profiles = calibrate_from_episodes(eps, scene, args.model)
    save_profiles(args.out, profiles)
    print(f"calibrated {len(profiles)} user(s) from {len(eps)} episode(s): {', '.join(profiles)}; wrote {args.out}")
    return 0


def _build_experiment(p: argparse.ArgumentParser) -> None:
    p.add_argument("name", choices=["e1", "e2"], help="E1: wall and ceiling panels; E2: nine ceiling panels, nine positions")
    p.add_argument("--iterations", type=int, default=None, help="iterations per target (default: the thesis' 15 / 5)")
    p.add_argument("--models", default=None, help="comma-separated ray models (default: all)")
    p.add_argument("--no-hand-geometry", action="store_true",
                   help="skip the rendered hand-geometry and fused rays (faster)")
    p.add_argument("--seed", type=int, default=0, help="random seed of the simulated noise")
    p.add_argument("--json", type=Path, default=None, help="write the results (per ray model) as JSON")
    p.add_argument("--plots", type=Path, default=None, help="write PNG plots to this folder")
    p.add_argument("--overwrite", action="store_true", help="replace an existing --json file")


def _run_experiment(args: argparse.Namespace) -> int:
    from deixis.experiments.report import format_experiment, plot_experiment
    from deixis.experiments.run import run_experiment

    if args.json is not None:
        _check_out(args.json, args.overwrite)
        _check_writable(args.json)
    if args.iterations is not None and args.iterations < 1:
        raise InputError(f"--iterations must be >= 1, got {args.iterations}")
    models = [m.strip() for m in args.models.split(",")] if args.models else None
    import sys

    print(f"simulating {args.name.upper()}" + ("" if args.no_hand_geometry else
          " with rendered hand geometry (a minute or two; --no-hand-geometry is faster)") + " ...",
          file=sys.stderr, flush=True)
    res = run_experiment(args.name, models=models, n_iterations=args.iterations, seed=args.seed,
                         hand_geometry=not args.no_hand_geometry, show_progress=True)
    print(format_experiment(res))
    if args.plots is not None:
        for name, path in plot_experiment(res, args.plots).items():
            print(f"wrote plot {name}: {path}")
    if args.json is not None:
        slim = {**res, "ray_models": {m: {k: v for k, v in r.items() if k != "rows"}
                                       for m, r in res["ray_models"].items()}}
        args.json.write_text(dumps(slim) + "\n")
        print(f"wrote {args.json}")
    return 0


register("targets", _run_targets, _build_targets, "pointing episodes and their targets from 3D skeletons")
register("calibrate", _run_calibrate, _build_calibrate, "fit per-user pointing calibration from recorded episodes")
register("experiment", _run_experiment, _build_experiment, "reproduce the thesis' experiments E1 / E2 in simulation")
