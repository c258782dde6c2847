"""``deixis scene fit SOURCE --out scene.yaml``: the dominant planes of a real room from depth."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from deixis.cli.common import register
from deixis.errors import InputError
from deixis.io.paths import check_output_file


def _build(p: argparse.ArgumentParser) -> None:
    p.add_argument("action", choices=["fit"], help="fit: find the floor, walls and ceiling by RANSAC")
    p.add_argument("source", help="an image folder (color/ depth/ camera.json), a seed-layout data set or a ROS bag")
    p.add_argument("--out", type=Path, required=True, help="scene YAML to write (planes; add your targets)")
    p.add_argument("--camera", type=Path, default=None, help="camera file (its cam2world sets the world frame)")
    p.add_argument("--frames", type=int, default=60, help="frames to read (their per-pixel median depth is used)")
    p.add_argument("--max-planes", type=int, default=4, help="most planes to find")
    p.add_argument("--tol", type=float, default=0.03, help="RANSAC inlier distance (m)")
    p.add_argument("--min-share", type=float, default=0.05, help="least share of the depth points a plane must hold")
    p.add_argument("--panels", default=None, metavar="COLSxROWS",
                   help="also place a grid of 0.6 m panels on the largest wall (e.g. 3x2), for a first try")
    p.add_argument("--all-planes", action="store_true",
                   help="keep every plane found; by default slanted planes and planes parallel to the largest "
                        "wall in front of it (furniture, people who stay put) are left out")
    p.add_argument("--overwrite", action="store_true", help="replace an existing --out file")


def _grid(text: str) -> tuple[int, int]:
    try:
        c, r = (int(x) for x in text.lower().split("x"))
    except ValueError:
        raise InputError(f"--panels: expected COLSxROWS such as 3x2, got {text!r}") from None
    if not (1 <= c <= 20 and 1 <= r <= 20):
        raise InputError(f"--panels: columns and rows must be 1..20, got {text!r}")
    return c, r


def _run(args: argparse.Namespace) -> int:
    import yaml

    from deixis.batch.recordings import open_source
    from deixis.scene_fit import fit_planes, panel_grid, room_planes, scene_dict, world_up
    from deixis.targets import scene_from_dict

    if args.frames < 1:
        raise InputError(f"--frames must be at least 1, got {args.frames}")
    if args.max_planes < 1:
        raise InputError(f"--max-planes must be at least 1, got {args.max_planes}")
    if not 0 < args.tol < 1:
        raise InputError(f"--tol must be in (0, 1) metres, got {args.tol}")
    if not 0 < args.min_share < 1:  # -1 let every speck of depth be a plane; 2 could never be met
        raise InputError(f"--min-share must be a share of the points in (0, 1), got {args.min_share}")
    panels = _grid(args.panels) if args.panels else None
    check_output_file(args.out, args.overwrite, "--out")
    src = open_source(args.source, args.camera, start=0, frames=args.frames, scene=None, topics={})
    wanted = args.frames
    if getattr(src, "stills", False) and wanted > 1:
        # the seed layout's samples are unrelated scenes: a per-pixel median over them is no room
        wanted = 1
        print(f"{args.source} holds unrelated stills: the planes are fitted to its first sample only")
    depths: list[Any] = []
    camera = None
    skipped, first_error = 0, ""
    try:
        for item in src:
            if len(depths) >= wanted:
                break
            if item.frame is None:
                skipped += 1
                first_error = first_error or item.error or ""
                continue
            camera = camera or item.frame.camera
            if item.frame.depth_z.shape != depths[0].shape if depths else False:
                skipped += 1
                continue
            depths.append(item.frame.depth_z)
    finally:
        src.close()
    if camera is None:
        raise InputError(f"{args.source}: no readable frame" + (f"; the first: {first_error}" if first_error else ""))
    planes = fit_planes(depths, camera, max_planes=args.max_planes, tol_m=args.tol, min_share=args.min_share)
    if not planes:
        raise InputError(f"{args.source}: no plane holds {args.min_share:.0%} of the depth points")
    dropped: list[tuple[Any, str]] = []
    if not args.all_planes:
        planes, dropped = room_planes(planes)
        if not planes:
            raise InputError(f"{args.source}: no floor, ceiling or wall found (pass --all-planes to keep "
                             f"{', '.join(p.name for p, _ in dropped)})")
    targets: list[dict[str, object]] = []
    if panels:
        walls = [p for p in planes if p.name.startswith("wall")]
        if not walls:
            raise InputError("--panels: no wall was found to put panels on")
        targets = panel_grid(max(walls, key=lambda p: p.inliers), cols=panels[0], rows=panels[1],
                             up=world_up(camera))
    data = scene_dict(planes, targets)
    scene_from_dict(data, str(args.out))  # what we write must load
    head = [f"# scene fitted by `deixis scene fit` from {len(depths)} depth frame(s) of {args.source}",
            "# world frame: the camera file's cam2world (camera frame when it has none); normals face the camera",
            "# add your targets: {id: T1, plane: wall, center: [x, y, z], size: [w, h]}"]
    for p in planes:
        head.append(f"#   {p.name}: {p.inliers} points ({100 * p.share:.0f}%), rms {100 * p.rms_m:.1f} cm")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text("\n".join(head) + "\n" + yaml.safe_dump(data, sort_keys=False, default_flow_style=None), encoding="utf-8")
    for p in planes:
        print(f"{p.name:8s} normal [{p.normal[0]:+.2f} {p.normal[1]:+.2f} {p.normal[2]:+.2f}]  "
              f"point [{p.point[0]:+.2f} {p.point[1]:+.2f} {p.point[2]:+.2f}] m  {100 * p.share:4.1f}% of points, "
              f"rms {100 * p.rms_m:.1f} cm")
    for p, why in dropped:
        print(f"left out {p.name}: {why} ({100 * p.share:.1f}% of points; --all-planes keeps it)")
    print(f"wrote {args.out} ({len(planes)} planes, {len(targets)} targets; {len(depths)} frames, {skipped} skipped)")
    return 0


register("scene", _run, _build, "fit a scene (floor, walls, ceiling) to the depth of a recording")
