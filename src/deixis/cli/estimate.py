"""``deixis estimate``: the 3D pointing direction of a hand in one RGB-D frame."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from deixis.cli.common import dumps, register
from deixis.errors import InputError
from deixis.outputs.records import (
    hand_direction_to_json,
    hand_report_to_json,
    person_detection_to_json,
)


def _methods_help() -> str:
    from deixis.direction import DEFAULT_METHOD, DIRECTION_METHODS

    return f"{DEFAULT_METHOD} (default), " + ", ".join(m for m in DIRECTION_METHODS if m != DEFAULT_METHOD)


def _build_estimate(p: argparse.ArgumentParser) -> None:
    p.add_argument("--color", required=True, type=Path, help="colour image (PNG/JPEG)")
    p.add_argument("--depth", required=True, type=Path,
                   help="depth image: 16-bit PNG (units of the camera's depth_scale), float TIFF or .npy metres")
    p.add_argument("--camera", required=True, type=Path, help="camera file (JSON or YAML)")
    p.add_argument("--hand-box", help="x0,y0,x1,y1 of the hand in pixels (omit to detect hands, "
                   "classify their gesture and estimate every pointing hand)")
    p.add_argument("--human-box", help="x0,y0,x1,y1 of the person (the sign reference)")
    p.add_argument("--method", default=None,
                   help=f"direction method: {_methods_help()}")
    p.add_argument("--noise", default="kinect", help="noise model for the bound: kinect, realsense_d4xx, constant")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--overlay", type=Path, default=None,
                   help="write the colour image with boxes, landmarks and the projected directions")
    p.add_argument("--overwrite", action="store_true", help="replace an existing overlay image")
    from deixis.cli.perception import add_detector_args

    add_detector_args(p)


def _run_estimate(args: argparse.Namespace) -> int:
    from deixis.estimate import estimate_hand_direction
    from deixis.frame import Box, RGBDFrame
    from deixis.io.cameras import load_camera
    from deixis.io.images import read_color, read_depth

    camera = load_camera(args.camera)
    color = read_color(args.color)
    depth = read_depth(args.depth, camera.depth_scale)
    # an unregistered sensor (an Azure Kinect calibration.json, a camera file with color and
    # depth2color): depth is mapped into the colour image first
    from deixis.registration import registered_for

    depth, camera = registered_for(color.shape, depth, camera)
    if depth.shape != color.shape[:2]:
        raise InputError(
            f"depth {args.depth} is {depth.shape[1]}x{depth.shape[0]} but colour {args.color} is "
            f"{color.shape[1]}x{color.shape[0]}; expected registered images of the same size"
        )
    frame = RGBDFrame(color, depth, camera)
    if args.overlay is not None:
        from deixis.io.images import IMAGE_SUFFIXES
        from deixis.io.paths import check_output_file, check_outputs_apart

        check_outputs_apart({"--overlay": args.overlay}, {"--color": args.color, "--depth": args.depth,
                                                          "--camera": args.camera})
        if args.overlay.is_dir() or args.overlay.suffix.lower() not in IMAGE_SUFFIXES:
            raise InputError(f"--overlay {args.overlay} must be an image file name ({', '.join(IMAGE_SUFFIXES)})")
        check_output_file(args.overlay, args.overwrite, "--overlay")
    if args.method is not None:
        from deixis.cli.methods import check_method

        check_method(args.method, {})
    if args.hand_box is None:
        return _run_detected(args, frame)
    hand_box = Box.parse(args.hand_box)
    human_box = Box.parse(args.human_box) if args.human_box else None
    res = estimate_hand_direction(frame, hand_box, human_box=human_box, method=args.method,
                                  noise=args.noise)
    out = hand_direction_to_json(res)
    if args.overlay is not None:
        _write_overlay(args.overlay, frame, [(hand_box, res, "hand")], quiet_stdout=args.json)
    if args.json:
        print(dumps(out))
    else:
        _print_estimate(out)
    return 0


def _write_overlay(path: Path, frame: Any, items: list[tuple[Any, Any, str]], draw: Any = None,
                   quiet_stdout: bool = False) -> None:
    from deixis.viz.overlay import draw_box, draw_direction

    img = frame.color.copy() if draw is None else draw
    for box, res, label in items:
        draw_box(img, box, (0, 255, 0), label)
        if res is not None and res.estimate.ok:
            draw_direction(img, frame.camera.intrinsics, res.estimate.origin, res.estimate.direction,
                           0.3, (255, 40, 40), 3)
    from deixis.io.images import write_color

    if not items:
        from deixis.viz.overlay import put_label

        put_label(img, "nothing found", (10, 22), (255, 255, 255))
    path.parent.mkdir(parents=True, exist_ok=True)
    write_color(path, img)
    print(f"wrote {path}", file=sys.stderr if quiet_stdout else sys.stdout)  # --json: stdout is JSON only


def _run_detected(args: argparse.Namespace, frame: Any) -> int:
    from deixis.cli.perception import _draw, make_classifier, make_detector
    from deixis.pointing import find_pointing_hands

    detector = make_detector(args, static=True)
    try:
        rep = find_pointing_hands(frame, detector, make_classifier(args), method=args.method,
                                  noise=args.noise)
    finally:
        detector.close()
    out = {"hands": [{**hand_report_to_json(h),
                      **({"direction": hand_direction_to_json(h.direction)}
                         if h.direction is not None else {})} for h in rep.hands],
           "people": [person_detection_to_json(p) for p in rep.detections.people],
           "timing_ms": {k: round(v, 3) for k, v in rep.timing_ms.items()}}
    if args.overlay is not None:
        base = _draw(frame.color, rep.detections, [h.gesture for h in rep.hands])
        _write_overlay(args.overlay, frame, [(h.detection.box, h.direction, "") for h in rep.hands
                                             if h.direction is not None], base, quiet_stdout=args.json)
    if args.json:
        print(dumps(out))
        return 0
    print(f"{len(rep.hands)} hand(s), {len(rep.pointing)} pointing, {len(rep.detections.people)} person(s)")
    for i, h in enumerate(rep.hands):
        d = h.detection
        print(f"hand {i}: box {list(d.box.xyxy)} {d.handedness} {h.gesture.label} ({h.gesture.score:.2f})")
        if h.direction is not None:
            _print_estimate(hand_direction_to_json(h.direction), indent="  ")
    t = rep.timing_ms
    print(f"time: {t['total']:.1f} ms (detect {t['detect']:.1f}, classify {t['classify']:.1f}, "
          f"direction {t['direction']:.1f})")
    return 0


def _fmt_vec(v: Sequence[float] | None, nd: int = 3) -> str:
    return "-" if v is None else "[" + ", ".join(f"{x:+.{nd}f}" for x in v) + "]"


def _print_estimate(out: dict[str, Any], indent: str = "") -> None:
    if out["status"] != "ok":
        print(f"{indent}failed: {out['reason']}")
        print(f"{indent}time: {out['time_ms']:.2f} ms")
        return
    sign = ("resolved" if out["sign_resolved"] else "unresolved") + f" ({out['sign_source']})"
    bound = f"{out['bound_deg']:.2f} deg" + ("" if out["bound_informative"] else " (uninformative)")
    print(f"{indent}direction (camera frame): {_fmt_vec(out['direction'])}  sign {sign}")
    print(f"{indent}origin (m):               {_fmt_vec(out['origin'])}")
    print(f"{indent}noise bound (Davis-Kahan): {bound}  (seed's eq. 5: {out['bound_seed_deg']:.2f} deg)  "
          f"sigma* = {1000 * out['sigma_star_m']:.1f} mm")
    print(f"{indent}points used: {out['points']} of {out['segment_points']}  method: {out['method']}")
    t = out["timing_ms"]
    print(f"{indent}time: {out['time_ms']:.2f} ms (segment {t['segment']:.2f}, human {t['human']:.2f}, "
          f"direction {t['direction']:.2f})")


register("estimate", _run_estimate, _build_estimate,
         "estimate the 3D pointing direction of a hand in an RGB-D frame")


