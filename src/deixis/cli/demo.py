"""``deixis demo``: the main job on the embedded default (no camera, no downloads)."""

from __future__ import annotations

import argparse
from pathlib import Path

from deixis.cli import dumps, register
from deixis.errors import InputError

#: what ``run_demo`` writes into ``--out``
DEMO_FILES = ("events.jsonl", "scene.yaml", "demo.mcap", "overlay.png", "ray_errors.png", "real")


def _only_demo(out: Path) -> bool:
    """True when ``out`` holds a previous demo's outputs and nothing else."""
    names = {p.name for p in out.iterdir()}
    return names <= set(DEMO_FILES) and {"events.jsonl", "scene.yaml"} <= names


def _build(p: argparse.ArgumentParser) -> None:
    p.add_argument("--out", type=Path, default=Path("deixis-demo"), help="output folder")
    p.add_argument("--frames", type=int, default=170, help="synthetic frames to render (second act)")
    p.add_argument("--seed", type=int, default=2024, help="seed of the synthetic sequence")
    p.add_argument("--data", type=Path, default=None,
                   help="a real recording (image folder) for the first act (default: ../shared/data's, "
                        "else the frames shipped in the package)")
    p.add_argument("--no-real", action="store_true", help="skip the real recording (first act)")
    p.add_argument("--overwrite", action="store_true", help="write into a --out folder that already holds files")
    p.add_argument("--no-mcap", action="store_true", help="skip the MCAP recording")
    p.add_argument("--json", action="store_true", help="print the report as JSON")


def _run(args: argparse.Namespace) -> int:
    from deixis.demo import run_demo

    if args.frames < 1:
        raise ValueError(f"--frames must be >= 1, got {args.frames}")
    if args.out.exists() and not args.out.is_dir():
        raise InputError(f"--out {args.out} is a file; expected a folder")
    # a previous demo's own files are replaced; anything else of the user's in the folder is not
    clash = sorted(p.name for p in args.out.iterdir() if p.name in DEMO_FILES) if args.out.is_dir() else []
    if clash and not args.overwrite and not _only_demo(args.out):
        from deixis.errors import OutputExistsError

        raise OutputExistsError(f"--out {args.out} already holds {', '.join(clash)} (not from a demo run); "
                                f"pass --overwrite to replace them, or choose another folder")
    import sys

    print(("deixis demo: a real recording, " if not args.no_real else "deixis demo: ")
          + f"MediaPipe on the sample photos, then {args.frames} synthetic frames through the pipeline ...",
          file=sys.stderr, flush=True)
    rep = run_demo(args.out, frames=args.frames, seed=args.seed, mcap=not args.no_mcap, real=not args.no_real,
                   data=args.data)
    if args.json:
        print(dumps({"real": rep.real, "photos": rep.photos, "events": rep.events, "summary": rep.summary,
                     "files": {k: str(v) for k, v in rep.files.items()}}))
        return 0
    r = rep.real
    if r:
        print(f"1. Real RealSense D435 recording ({r['recording']}): MediaPipe, arm decision, rays, "
              f"scene fitted to its depth")
        print("   planes: " + ", ".join(f"{n} ({s}% of points)" for n, s in r["planes"])
              + f"; {r['targets']} panels on the back wall (the people point up, sideways and at the camera, "
              "away from it: most rays hit no panel)")
        step = max(len(r["lines"]) // 10, 1)  # about ten frames: the rest are in frames.jsonl
        for line in r["lines"][::step]:
            print(f"   {line}")
        for e in r["episodes"]:
            print(f"   episode {e['episode']}: person {e['person']} {e['arm']} arm, {e['frames']} frames -> "
                  f"{e['target'] or 'no target'} ({e['plane'] or 'no plane hit'})")
        print(f"   {r['pointing_frames']} of {r['frames']} frames with someone pointing; "
              f"pipeline median {r['median_ms']} ms per frame")
    print("\n1b. MediaPipe (embedded) on the real sample photos")
    for p in rep.photos:
        if "note" in p:
            print(f"   {p['note']}")
        else:
            hands = ", ".join(f"{h} hand {g}" for h, g in p["hands"]) or "no hands"
            print(f"   {p['image']}: {hands}; {p['people']} person(s), {p['keypoints']} keypoints ({p['ms']} ms)")
    print("\n2. SYNTHETIC (a second act: rendered frames, the generator's boxes and keypoints stand in for "
          "the detector):\n   a person pointing at panels and a cup, through the full pipeline: events")
    for e in rep.events:
        if e["event"] == "heartbeat":
            continue
        verb = "first aims at" if e["event"] == "episode_started" else "chose"
        tgt = f"{verb} {e['target']} (the ray reaches the {e['plane']})" if e.get("target") else "aims at nothing"
        truth = f" (truth {e['true_target']})" if "true_target" in e else ""
        print(f"   t={e['t']:6.2f}s {e['event']:<16} person {e['person']} {e['arm']:<5} {tgt}{truth}")
    s = rep.summary
    print(f"\n3. Accuracy: {s['episodes_correct_target']}/{s['episodes']} episodes chose the true target "
          f"({s['gestures']} gestures); median angle to the true finger direction: "
          + ", ".join(f"{m} {v}°" for m, v in s["median_ray_error_deg"].items() if v is not None))
    print(f"   pipeline median {s['median_pipeline_ms']} ms per frame; {s['wall_time_s']} s in all")
    for name, path in rep.files.items():
        print(f"   wrote {name}: {path}")
    return 0


register("demo", _run, _build, "run deixis end to end on the embedded default (no camera, no downloads)")
