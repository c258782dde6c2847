"""``deixis estimate``: the 3D pointing direction of a hand in one RGB-D frame."""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from deixis.cli import dumps, register
from deixis.errors import InputError


def _build_estimate(p: argparse.ArgumentParser) -> None:
    p.add_argument("--color", required=True, type=Path, help="colour image (PNG/JPEG)")
    p.add_argument("--depth", required=True, type=Path,
                   help="depth image: 16-bit PNG (units of the camera's depth_scale), float TIFF or .npy metres")
    p.add_argument("--camera", required=True, type=Path, help="camera file (JSON or YAML)")
    p.add_argument("--hand-box", help="x0,y0,x1,y1 of the hand in pixels (omit to detect hands)")
    p.add_argument("--human-box", help="x0,y0,x1,y1 of the person (the sign reference)")
    p.add_argument("--method", default=None,
                   help="direction method: plane_sweep (default), plane_sweep_ref, pca, distal_line")
    p.add_argument("--noise", default="kinect", help="noise model for the bound: kinect, realsense_d4xx, constant")
    p.add_argument("--json", action="store_true", help="print one JSON object")


def _run_estimate(args: argparse.Namespace) -> int:
    from deixis.camera import load_camera
    from deixis.estimate import estimate_hand_direction
    from deixis.frame import Box, RGBDFrame
    from deixis.io.images import read_color, read_depth

    camera = load_camera(args.camera)
    color = read_color(args.color)
    depth = read_depth(args.depth, camera.depth_scale)
    if depth.shape != color.shape[:2]:
        raise InputError(
            f"depth {args.depth} is {depth.shape[1]}x{depth.shape[0]} but colour {args.color} is "
            f"{color.shape[1]}x{color.shape[0]}; expected registered images of the same size"
        )
    frame = RGBDFrame(color, depth, camera)
    if args.hand_box is None:
        raise InputError("--hand-box is required (x0,y0,x1,y1 in pixels)")
    hand_box = Box.parse(args.hand_box)
    human_box = Box.parse(args.human_box) if args.human_box else None
    res = estimate_hand_direction(frame, hand_box, human_box=human_box, method=args.method,
                                  noise=args.noise)
    out = res.to_dict()
    if args.json:
        print(dumps(out))
    else:
        _print_estimate(out)
    return 0


def _fmt_vec(v: Sequence[float] | None, nd: int = 3) -> str:
    return "-" if v is None else "[" + ", ".join(f"{x:+.{nd}f}" for x in v) + "]"


def _print_estimate(out: dict[str, Any]) -> None:
    if out["status"] != "ok":
        print(f"failed: {out['reason']}")
        print(f"time: {out['time_ms']:.2f} ms")
        return
    sign = ("resolved" if out["sign_resolved"] else "unresolved") + f" ({out['sign_source']})"
    bound = f"{out['bound_deg']:.2f} deg" + ("" if out["bound_informative"] else " (uninformative)")
    print(f"direction (camera frame): {_fmt_vec(out['direction'])}  sign {sign}")
    print(f"origin (m):               {_fmt_vec(out['origin'])}")
    print(f"noise bound (Davis-Kahan): {bound}  (seed's eq. 5: {out['bound_seed_deg']:.2f} deg)  "
          f"sigma* = {1000 * out['sigma_star_m']:.1f} mm")
    print(f"points used: {out['points']} of {out['segment_points']}  method: {out['method']}")
    t = out["timing_ms"]
    print(f"time: {out['time_ms']:.2f} ms (segment {t['segment']:.2f}, human {t['human']:.2f}, "
          f"direction {t['direction']:.2f})")


register("estimate", _run_estimate, _build_estimate,
         "estimate the 3D pointing direction of a hand in an RGB-D frame")


