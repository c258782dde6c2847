"""``deixis detect`` (hands, people and gestures in colour images) and ``deixis train-gesture``."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from deixis.cli.common import dumps, one_line, register
from deixis.errors import InputError


def add_detector_args(p: argparse.ArgumentParser) -> None:
    """The detector and gesture options shared by detect / estimate / run."""
    p.add_argument("--detector", default="mediapipe", choices=["mediapipe", "onnx", "darknet"],
                   help="hand and person detector (default: the embedded MediaPipe)")
    p.add_argument("--model", type=Path, default=None, help="ONNX model (--detector onnx)")
    p.add_argument("--darknet", nargs=2, type=Path, metavar=("CFG", "WEIGHTS"), default=None,
                   help="Darknet cfg and weights (--detector darknet)")
    p.add_argument("--detector-config", type=Path, default=None, help="YOLO class/input config (JSON/YAML)")
    p.add_argument("--gesture", default="landmarks", choices=["landmarks", "cnn"],
                   help="pointing-gesture classifier")
    p.add_argument("--gesture-model", type=Path, default=None,
                   help="gesture model file (ONNX for cnn; JSON for landmarks, default: shipped)")


def make_detector(args: argparse.Namespace, static: bool = True) -> Any:
    from deixis.perception import get_detector

    if args.detector == "mediapipe":
        return get_detector("mediapipe", static_image_mode=static)
    if args.detector == "onnx":
        if args.model is None:
            raise InputError("--detector onnx needs --model PATH.onnx")
        return get_detector("onnx", model=str(args.model), config=args.detector_config)
    if args.darknet is None:
        raise InputError("--detector darknet needs --darknet CFG WEIGHTS")
    return get_detector("darknet", cfg=str(args.darknet[0]), weights=str(args.darknet[1]),
                        config=args.detector_config)


def make_classifier(args: argparse.Namespace) -> Any:
    from deixis.perception import get_gesture_classifier

    if args.gesture == "cnn":
        if args.gesture_model is None:
            raise InputError("--gesture cnn needs --gesture-model PATH.onnx (train one with deixis train-gesture)")
        return get_gesture_classifier("cnn", model_path=args.gesture_model)
    return get_gesture_classifier("landmarks", path=args.gesture_model)


def _build_detect(p: argparse.ArgumentParser) -> None:
    p.add_argument("images", nargs="+", type=Path, help="colour images (PNG/JPEG)")
    add_detector_args(p)
    p.add_argument("--json", action="store_true", help="one JSON object per image")
    p.add_argument("--overlay", type=Path, default=None,
                   help="overlay image to write (a folder when several images are given)")
    p.add_argument("--overwrite", action="store_true", help="replace existing overlay images")


def _draw(img: Any, det: Any, gestures: list[Any]) -> Any:
    import numpy as np

    from deixis.perception.keypoints import BODY_EDGES, HAND_EDGES
    from deixis.viz.overlay import draw_box, draw_landmarks

    out = img.copy()
    for p in det.people:
        draw_box(out, p.box, (255, 255, 0), f"person {p.score:.2f}")
        if p.keypoints_px:
            names = list(p.keypoints_px)
            pts = np.array([p.keypoints_px[n] for n in names], dtype=np.float64)
            edges = [(names.index(a), names.index(b)) for a, b in BODY_EDGES if a in names and b in names]
            draw_landmarks(out, pts, (0, 200, 255), edges)
    for h, g in zip(det.hands, gestures, strict=True):
        color = (255, 40, 40) if g.label == "pointing" else (0, 255, 0)
        draw_box(out, h.box, color, f"{h.handedness} {g.display}")
        if h.landmarks_px is not None:
            draw_landmarks(out, h.landmarks_px, color, HAND_EDGES)
    return out


def _run_detect(args: argparse.Namespace) -> int:
    from deixis.io.images import read_color
    from deixis.outputs.records import (
        gesture_fields,
        hand_detection_to_json,
        person_detection_to_json,
    )
    from deixis.perception import associate

    targets = _overlay_targets(args)
    detector = make_detector(args, static=True)
    clf = make_classifier(args)
    failed: list[str] = []
    try:
        for path in args.images:
            try:
                img = read_color(path)
            except InputError as exc:
                if len(args.images) == 1:
                    raise
                # one bad image of several is reported and skipped; the exit status says so at the end
                failed.append(str(exc))
                if args.json:
                    print(dumps({"image": str(path), "error": str(exc)}))
                print(one_line(f"deixis detect: skipped {path}: {exc}"), file=sys.stderr)
                continue
            det = associate(detector.detect(img))
            gestures = [clf(img, h) for h in det.hands]
            hands = []
            for h, g in zip(det.hands, gestures, strict=True):
                hands.append({**hand_detection_to_json(h), **gesture_fields(g)})
            out: dict[str, Any] = {"image": str(path), "hands": hands,
                                   "people": [person_detection_to_json(p) for p in det.people],
                                   "timing_ms": {k: round(v, 2) for k, v in det.timing_ms.items()}}
            if args.json:
                print(dumps(out))
            else:
                print(f"{path}: {len(hands)} hand(s), {len(out['people'])} person(s) "
                      f"in {det.timing_ms.get('total', 0):.1f} ms")
                for i, hd in enumerate(hands):
                    print(f"  hand {i}: box {hd['box']} {hd['handedness']} {gestures[i].display} "
                          f"(probability of pointing), detection score {hd['score']:.2f}")
                for i, p in enumerate(out["people"]):
                    print(f"  person {i}: box {p['box']} {len(p['keypoints_px'])} keypoints")
            if targets:
                from deixis.io.images import write_color

                drawn = _draw(img, det, gestures)
                if not det.hands and not det.people:
                    from deixis.viz.overlay import put_label

                    put_label(drawn, "nothing found", (10, 22), (255, 255, 255))
                targets[path].parent.mkdir(parents=True, exist_ok=True)
                write_color(targets[path], drawn)
                print(f"wrote {targets[path]}", file=sys.stderr if args.json else sys.stdout)  # --json: JSON only
    finally:
        detector.close()
    if failed:
        raise InputError(f"{len(failed)} of {len(args.images)} images could not be read; the first: {failed[0]}")
    return 0


def _overlay_targets(args: argparse.Namespace) -> dict[Path, Path]:
    """Where each image's overlay goes, checked before any image is processed: no two images
    with one name, nothing replaced without --overwrite, no overlay over an input."""
    from deixis.io.images import IMAGE_SUFFIXES
    from deixis.io.paths import check_output_file, check_outputs_apart

    if args.overlay is None:
        return {}
    o = args.overlay
    many = len(args.images) > 1 or o.is_dir() or o.suffix == ""
    if many and o.exists() and not o.is_dir():
        raise InputError(f"--overlay {o} is a file; with several images it must be a folder")
    if not many and o.suffix.lower() not in IMAGE_SUFFIXES:
        raise InputError(f"--overlay {o} must be an image file ({', '.join(IMAGE_SUFFIXES)}) or a folder")
    targets: dict[Path, Path] = {}
    seen: dict[Path, Path] = {}
    for path in args.images:
        t = o / f"{path.stem}_overlay.png" if many else o
        if t in seen:
            raise InputError(f"--overlay: {seen[t]} and {path} would both write {t} (same file name); "
                             f"run them separately")
        seen[t] = path
        check_output_file(t, args.overwrite, "--overlay")
        targets[path] = t
    check_outputs_apart({f"--overlay ({t.name})": t for t in targets.values()},
                        {f"image {p}": p for p in args.images})
    return targets


def _build_train(p: argparse.ArgumentParser) -> None:
    p.add_argument("data", type=Path, help="cnn: a folder of pointing/ and non_pointing/ crops; "
                   "landmarks: a CSV of label + 42 landmark values")
    p.add_argument("--model", dest="kind", default="cnn", choices=["cnn", "landmarks"],
                   help="what to train (default: the seed's CNN)")
    p.add_argument("--out", type=Path, default=None, help="output (default gesture.onnx / gesture_landmarks.json)")
    p.add_argument("--epochs", type=int, default=20, help="cnn: training epochs (landmarks: the shipped recipe's)")
    p.add_argument("--patience", type=int, default=5, help="cnn: early stopping patience (epochs)")
    p.add_argument("--seed", type=int, default=0, help="seed of the split and the initial weights")
    p.add_argument("--overwrite", action="store_true", help="replace an existing --out file")


def _check_two_classes(csv_path: Path) -> None:
    """A landmark CSV must hold both classes, else "100%" accuracy means nothing."""
    import csv

    from deixis.io.structured import read_text

    text = read_text(csv_path, "landmark CSV")
    labels: dict[str, int] = {}
    for row in csv.reader(text.splitlines()):
        if row and row[0].strip() and row[0].strip().lower() != "label":
            labels[row[0].strip()] = labels.get(row[0].strip(), 0) + 1
    from deixis.training.landmarks import POINTING_LABELS

    pointing = {str(x) for x in POINTING_LABELS}
    if len(labels) < 2 or not (set(labels) & pointing) or not (set(labels) - pointing):
        found = ", ".join(f"{k} ({v} rows)" for k, v in labels.items()) or "none"
        raise InputError(f"landmark CSV {csv_path}: training needs two classes (pointing and non-pointing); "
                         f"found {found}")


def _pct(x: float | None) -> str:
    return "-" if x is None else f"{100 * x:.1f}%"


def _table(table: dict[str, Any]) -> str:
    lines = [f"{'split':<11}{'pointing':>9}{'acc':>8}{'non-pointing':>14}{'acc':>8}{'total':>7}{'acc':>8}"
             f"{'unclear':>9}"]
    for name, r in table.items():
        lines.append(f"{name:<11}{r['pointing']:>9}{_pct(r.get('pointing_accuracy')):>8}"
                     f"{r['non_pointing']:>14}{_pct(r.get('non_pointing_accuracy')):>8}"
                     f"{r.get('total', 0):>7}{_pct(r.get('accuracy')):>8}{_pct(r.get('abstained')):>9}")
    return "\n".join(lines)


def _shapes(shapes: dict[str, Any]) -> str:
    lines = [f"{'edited shape (test block)':<28}{'should be':>14}{'accuracy':>10}{'unclear':>9}"]
    for name, r in shapes.items():
        lines.append(f"{name:<28}{r['target'].replace('_', ' '):>14}{_pct(r.get('accuracy')):>10}"
                     f"{_pct(r['abstained']):>9}")
    return "\n".join(lines)


def _run_train(args: argparse.Namespace) -> int:
    from deixis.io.paths import check_output_file

    out = args.out or Path("gesture.onnx" if args.kind == "cnn" else "gesture_landmarks.json")
    check_output_file(out, args.overwrite, "--out")
    if args.epochs < 1:
        raise InputError(f"--epochs must be >= 1, got {args.epochs}")
    if args.patience < 1:
        raise InputError(f"--patience must be >= 1, got {args.patience}")
    from deixis.io.paths import check_outputs_apart

    check_outputs_apart({"--out": out}, {"DATA": args.data})
    if args.kind == "landmarks":
        _check_two_classes(args.data)
        from deixis.training.landmarks import train_landmark_classifier

        model, report = train_landmark_classifier(args.data, seed=args.seed)
        out.write_text(json.dumps(model, separators=(",", ":")))
        print(f"trained on {args.data} ({len(report['epochs'])} MLPs, {report['epochs']} epochs; contiguous blocks per class: "
              f"{report['counts']})")
        print(_table(report["table"]))
        print(_shapes(report["shapes"]))
        print(f"wrote {out}")
        return 0
    from deixis._progress import progress
    from deixis.training.cnn import train_gesture_cnn

    def show(e: dict[str, float]) -> None:
        print(f"epoch {int(e['epoch']):>3}: train loss {e['train_loss']:.4f}  "
              f"validation accuracy {100 * e['val_accuracy']:.1f}%  ({e['seconds']:.1f} s)", flush=True)

    del progress
    report = train_gesture_cnn(args.data, out, epochs=args.epochs, patience=args.patience,
                               seed=args.seed, on_epoch=show)
    print(f"best validation accuracy {100 * report['best_val_accuracy']:.1f}% after "
          f"{report['epochs_run']} epochs")
    print(_table(report["table"]))
    print(f"wrote {out} (run it with --gesture cnn --gesture-model {out})")
    return 0


register("detect", _run_detect, _build_detect, "detect hands, people and pointing gestures in colour images")
register("train-gesture", _run_train, _build_train, "train a pointing-gesture classifier (CNN or landmarks)")
