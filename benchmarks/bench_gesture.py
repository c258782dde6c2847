"""Is this hand pointing? The gesture classifiers measured on an honest split (issue 11).

Sections (``--section``, default all):

- ``landmarks``: the landmark classifier trained with the shipped recipe on contiguous blocks of
  the 4,450 real rows of ``hand-keypoints-open-fist-pointer`` (per class: first 70% train, next
  15% validation for early stopping, last 15% test; 15 training rows dropped next to each held-out
  block). Table IV layout on the real rows, then the accuracy per edited shape on the test block
  (shapes built from test-block rows with the ``"test"`` edit ranges), and a blocked
  cross-validation (the test block at five positions of the capture).
- ``selection`` (not in ``all``; ~15 min): how the shipped recipe was chosen. A blocked
  cross-validation *inside* the first 85% of each class (the rows before the test block): four
  contiguous test folds at 0, 28, 57 and 85% of those rows (validation the block before each),
  two MLPs per candidate, the edited shapes built from each fold's held-out rows. The candidates,
  in the order they were tried; the test block is never touched.
- ``failures``: the last block's real rows the shipped model gets wrong, per class, as runs of
  consecutive CSV lines, with how far the index reaches (tip-to-wrist over knuckle-to-wrist).
- ``detection``: hands found by the embedded MediaPipe on real photos and video frames, with and
  without the padded low-confidence second pass: ``hands.jpg``, ``pose.jpg``, every 5th frame of
  ``asl_hand.25fps.mp4``, and close-ups cut from those frames (the reference hand box shrunk by
  the reference hand box exactly (the hand touches every border), or shrunk by 10% (it runs off).
- ``cnn``: the seed's CNN trained on crops of the real hand video (labels from the landmark
  classifier on the reference keypoints) + synthetic crops, split in contiguous blocks of the
  video with a gap; test accuracy.
- ``realsense``: MediaPipe hands on the colour frames of ``realsense-two-people-pointing``,
  matched to hand-labelled persons/arms by the labelled wrist (nearest within 40 px), and the
  classifier's answers against the labels (pointing arms vs resting hands).

Run: python benchmarks/bench_gesture.py [--section landmarks|selection|failures|detection|cnn|realsense]
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))
warnings.filterwarnings("ignore")

from _common import machine  # noqa: E402

DATA = Path(os.environ.get("DEIXIS_SAMPLE_DATA", ROOT.parent / "shared" / "data"))
CSV = DATA / "hand-keypoints-open-fist-pointer" / "keypoint.csv"
TFJS = DATA / "tfjs-hands-pose"
REALSENSE = DATA / "realsense-two-people-pointing"
LABEL_DIRS = [ROOT / "benchmarks" / "labels" / "realsense-two-people-pointing",
              Path("/work/main/benchmarks/labels/realsense-two-people-pointing")]
CV_STARTS = (0.0, 0.2125, 0.425, 0.6375, 0.85)
INSIDE_STARTS = (0.0, 0.2833, 0.5667, 0.85)
#: the recipe shipped before this selection, and the candidates tried (changes to it), in order
PREVIOUS = {"hidden": 48, "per_shape": 160, "tilt_deg": 50.0, "pointing_weight": 1.0, "tilt_copies": 1,
            "edits": "train", "shape_tilt_deg": None, "features": "v2", "tta_squeeze_deg": 0.0}
_COMBO = {"edits": "wide", "hidden": 96, "per_shape": 320, "pointing_weight": 1.5, "tilt_deg": 65.0,
          "tilt_copies": 2}
CANDIDATES = {
    "previous recipe": {},
    "palm affine-frame features (v3)": {"features": "v3"},
    "turns up to 65 deg, 2 copies": {"tilt_deg": 65.0, "tilt_copies": 2},
    "wider edits": {"edits": "wide"},
    "wider edits, pointing weight 1.5": {"edits": "wide", "pointing_weight": 1.5},
    "wider edits, 96 hidden, 320 per shape": {"edits": "wide", "hidden": 96, "per_shape": 320},
    "all of the above but v3 (combo)": _COMBO,
    "combo, shapes turned up to 25 deg only": {**_COMBO, "shape_tilt_deg": 25.0},
    "... + v3 features": {**_COMBO, "shape_tilt_deg": 25.0, "features": "v3"},
    "... 128 hidden, weight decay 3e-4": {**_COMBO, "shape_tilt_deg": 25.0, "hidden": 128, "weight_decay": 3e-4},
    "... turns up to 70 deg, 3 copies": {**_COMBO, "shape_tilt_deg": 25.0, "tilt_deg": 70.0, "tilt_copies": 3},
    "... 480 per shape (shipped)": {**_COMBO, "shape_tilt_deg": 25.0, "per_shape": 480},
}
_SHIPPED = CANDIDATES["... 480 per shape (shipped)"]
CANDIDATES.update({
    "torch trainer: class-balanced loss": {**_SHIPPED, "class_balance": True, "pointing_weight": 1.0},
    "torch trainer: finger-spread features (v4)": {**_SHIPPED, "features": "v4"},
    "torch trainer: shapes turned up to 45 deg": {**_SHIPPED, "shape_tilt_deg": 45.0},
    "torch trainer: 3 turned copies": {**_SHIPPED, "tilt_copies": 3},
    "torch trainer: wider edits still": {**_SHIPPED, "edits": "wider"},
    "torch trainer: v4 + class-balanced loss": {**_SHIPPED, "features": "v4", "class_balance": True,
                                                "pointing_weight": 1.0},
    "torch trainer: v4, 128 hidden": {**_SHIPPED, "features": "v4", "hidden": 128},
    # this round: more members, and averaging over views squeezed out of the image plane
    "480 per shape, 5 members": {**_SHIPPED, "members": 5},
    "480 per shape, 8 members": {**_SHIPPED, "members": 8},
    "480 per shape, test-time squeezes by cos 65 deg": {**_SHIPPED, "tta_squeeze_deg": 65.0},
    "480 per shape, 5 members, test-time squeezes by cos 65 deg": {**_SHIPPED, "members": 5,
                                                                   "tta_squeeze_deg": 65.0},
})


def pct(x: float | None) -> str:
    return "-" if x is None else f"{100 * x:.1f}%"


def table_iv(table: dict) -> list[str]:
    out = ["| split | pointing | accuracy | non-pointing | accuracy | total | accuracy | unclear (abstained) | "
           "answered right (abstain = wrong) |",
           "|---|---|---|---|---|---|---|---|---|"]
    for name, r in table.items():
        out.append(f"| {name} | {r['pointing']} | {pct(r['pointing_accuracy'])} | {r['non_pointing']} | "
                   f"{pct(r['non_pointing_accuracy'])} | {r['total']} | {pct(r['accuracy'])} | {pct(r.get('abstained'))} | "
                   f"{pct(r.get('accuracy_abstain_wrong'))} |")
    return out


def section_landmarks() -> dict:
    from deixis.training.landmarks import train_landmark_classifier

    t0 = time.perf_counter()
    _, rep = train_landmark_classifier(CSV, seed=0)
    secs = time.perf_counter() - t0
    print(f"## Landmark classifier: contiguous blocks of {CSV.name} (trained in {secs:.1f} s, "
          f"{len(rep['epochs'])} MLPs averaged, epochs {rep['epochs']})\n")
    print("\n".join(table_iv(rep["table"])))
    print("\n(accuracy: the decision at P(pointing) = 0.5; unclear: P in the abstain band 0.3..0.7)\n")
    print("Edited shapes on the test block (built from test-block rows, test edit ranges):\n")
    print("| shape | should be | n | accuracy | answered right (abstain = wrong) | unclear |")
    print("|---|---|---|---|---|---|")
    for name, r in rep["shapes"].items():
        print(f"| {name} | {r['target'].replace('_', ' ')} | {r['n']} | {pct(r.get('accuracy'))} | "
              f"{pct(r.get('accuracy_abstain_wrong'))} | {pct(r['abstained'])} |")
    print("\nBlocked cross-validation (per class, the test block starts at the given fraction of "
          "the capture; validation is the block before it):\n")
    print("| test block from | accuracy | pointing | non-pointing | edited shapes (mean / min) |")
    print("|---|---|---|---|---|")
    cv = []
    for s in CV_STARTS:
        _, r = train_landmark_classifier(CSV, seed=0, test_start=s)
        t = r["table"]["test"]
        accs = [v["accuracy"] for v in r["shapes"].values() if "accuracy" in v]
        cv.append((t["accuracy"], t["pointing_accuracy"], t["non_pointing_accuracy"], np.mean(accs), min(accs)))
        print(f"| {s:.2f} | {pct(cv[-1][0])} | {pct(cv[-1][1])} | {pct(cv[-1][2])} | "
              f"{pct(cv[-1][3])} / {pct(cv[-1][4])} |")
    m = np.mean(cv, axis=0)
    print(f"| mean | {pct(m[0])} | {pct(m[1])} | {pct(m[2])} | {pct(m[3])} / {pct(float(np.min(cv, axis=0)[4]))} |\n")
    return rep


def section_selection(only: list[str] | None = None, seed: int = 0) -> None:
    from deixis.training.landmarks import train_landmark_classifier

    print("## Recipe selection: blocked cross-validation inside the first 85% of each class "
          f"(test folds from {', '.join(f'{x:.2f}' for x in INSIDE_STARTS)} of those rows, 2 MLPs each, seed {seed})\n")
    print("| candidate | accuracy | pointing | edited shapes (mean) | weakest shape (mean over folds) | score |")
    print("|---|---|---|---|---|---|")
    for name, change in CANDIDATES.items():
        if only and not any(o in name for o in only):
            continue
        rows, per_shape = [], {}
        for s in INSIDE_STARTS:
            _, r = train_landmark_classifier(CSV, seed=seed, test_start=s, within=0.85,
                                             **{**PREVIOUS, "members": 2, **change})
            sh = {k: v["accuracy"] for k, v in r["shapes"].items() if "accuracy" in v and "test only" not in k}
            for k, v in sh.items():
                per_shape.setdefault(k, []).append(v)
            t = r["table"]["test"]
            rows.append((t["accuracy"], t["pointing_accuracy"], float(np.mean(list(sh.values())))))
        m = np.mean(rows, axis=0)
        weak = min(per_shape, key=lambda k: np.mean(per_shape[k]))
        print(f"| {name} | {pct(m[0])} | {pct(m[1])} | {pct(m[2])} | {weak} {pct(float(np.mean(per_shape[weak])))} | "
              f"{100 * float(np.mean(m)):.2f} |")
    print("\n(score: the mean of the three; the same candidate with seed 1 moves it by about 0.2)\n")


def _runs(flags: np.ndarray) -> list[tuple[int, int]]:
    """(first, last) positions of each run of True."""
    edges = np.diff(np.concatenate([[0], flags.astype(int), [0]]))
    return list(zip(np.flatnonzero(edges == 1).tolist(), (np.flatnonzero(edges == -1) - 1).tolist(), strict=True))


def section_failures() -> None:
    """Which real rows of the last block the shipped model gets wrong, by class, as runs of
    consecutive CSV lines (read after the recipe was fixed; nothing was relabelled)."""
    from deixis.perception.gesture import LandmarkGestureClassifier
    from deixis.perception.hand_shape import align_hand
    from deixis.training.landmarks import block_split, load_keypoint_csv

    lm, labels = load_keypoint_csv(CSV)
    test = block_split(labels)["test"]
    p = LandmarkGestureClassifier().predict_landmarks(lm[test])
    wrong = (p >= 0.5) != (labels[test] == 2)
    q = align_hand(lm[test])
    reach = np.linalg.norm(q[:, 8], axis=1) / np.linalg.norm(q[:, 5], axis=1)
    print(f"## The last block's errors (shipped model): {int(wrong.sum())} of {len(test)} rows wrong at 0.5, "
          f"{int(((p > 0.3) & (p < 0.7)).sum())} in the abstain band\n")
    print("| class | rows | wrong | runs of wrong rows (CSV lines) | P(pointing) of the wrong rows (median) | "
          "index reach, right / wrong rows (median) |")
    print("|---|---|---|---|---|---|")
    for c, name in ((0, "open"), (1, "fist"), (2, "pointer")):
        m = labels[test] == c
        w, lines = wrong[m], test[m] + 1
        runs = ", ".join(f"{lines[a]}" if a == b else f"{lines[a]}-{lines[b]}" for a, b in _runs(w))
        med = f"{np.median(p[m][w]):.2f}" if w.any() else "-"
        rw = f"{np.median(reach[m][w]):.2f}" if w.any() else "-"
        print(f"| {name} | {int(m.sum())} | {int(w.sum())} | {runs or '-'} | {med} | {np.median(reach[m][~w]):.2f} / {rw} |")
    print()


def _frames(path: Path, stride: int) -> list[tuple[int, np.ndarray]]:
    import cv2

    cap = cv2.VideoCapture(str(path))
    out, i = [], 0
    while True:
        ok, bgr = cap.read()
        if not ok:
            break
        if i % stride == 0:
            out.append((i, cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)))
        i += 1
    cap.release()
    return out


def section_detection() -> None:
    from deixis.io.images import read_color
    from deixis.perception.mediapipe_backend import MediaPipeDetector

    refs = np.asarray(json.loads((TFJS / "asl_hand.full.json").read_text()))[:, :, :2]
    frames = _frames(TFJS / "asl_hand.25fps.mp4", 5)
    closeups: dict[float, list] = {0.0: [], 0.1: []}
    for shrink, out in closeups.items():
        for i, img in frames[::2]:
            x0, y0 = refs[i].min(axis=0)
            x1, y1 = refs[i].max(axis=0)
            dx, dy = shrink * (x1 - x0), shrink * (y1 - y0)
            a, b = int(max(x0 + dx, 0)), int(max(y0 + dy, 0))
            out.append((i, img[b : int(y1 - dy), a : int(x1 - dx)].copy(), (a, b)))
    sets = {
        "hands.jpg (2 hands)": ([read_color(TFJS / "hands.jpg")], 2, None),
        "pose.jpg (2 hands, small)": ([read_color(TFJS / "pose.jpg")], 2, None),
        f"asl video, every 5th frame ({len(frames)})": ([f for _, f in frames], 1,
                                                        [(refs[i], (0, 0)) for i, _ in frames]),
        f"asl close-ups, hand box touching every border ({len(closeups[0.0])})": (
            [c for _, c, _ in closeups[0.0]], 1, [(refs[i], o) for i, _, o in closeups[0.0]]),
        f"asl close-ups, hand cut 10% inside every border ({len(closeups[0.1])})": (
            [c for _, c, _ in closeups[0.1]], 1, [(refs[i], o) for i, _, o in closeups[0.1]]),
    }
    print("## Hands found by MediaPipe (static mode), first pass only vs with the padded "
          "second pass (detection confidence 0.2, 25% edge padding)\n")
    print("| images | hands expected | first pass | with second pass | of which near the reference (< 30 px) |")
    print("|---|---|---|---|---|")
    for name, (imgs, per, ref) in sets.items():
        counts = []
        near = 0
        for second in (False, True):
            n = 0
            with MediaPipeDetector(static_image_mode=True, pose=False, second_pass=second) as det:
                for k, img in enumerate(imgs):
                    hands = det.detect(img).hands
                    n += min(len(hands), per)
                    if second and ref is not None and hands:
                        r, off = ref[k]
                        err = min(np.linalg.norm(h.landmarks_px + off - r, axis=1).mean() for h in hands)
                        near += int(err < 30)
            counts.append(n)
        total = per * len(imgs)
        print(f"| {name} | {total} | {counts[0]} | {counts[1]} | {near if ref is not None else '-'} |")
    print()


def section_cnn() -> None:
    from deixis.io.images import read_color
    from deixis.io.isl import read_gesture_set
    from deixis.perception.gesture_cnn import CnnGestureClassifier
    from deixis.training.cnn import train_gesture_cnn
    from deixis.training.crops import write_gesture_set

    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        counts = write_gesture_set(Path(tmp) / "set", video=TFJS / "asl_hand.25fps.mp4",
                                   video_keypoints=TFJS / "asl_hand.full.json", video_stride=2,
                                   synthetic=120, seed=2)
        rep = train_gesture_cnn(Path(tmp) / "set", Path(tmp) / "g.onnx", epochs=20, patience=6, seed=0,
                                threads=1)
        clf = CnnGestureClassifier(Path(tmp) / "g.onnx")
        crops = [c for c in read_gesture_set(Path(tmp) / "set") if c.split == "test"]
        p = clf.predict_crops([read_color(c.path) for c in crops])
        names = [c.path.name for c in crops]
        y = np.array([c.label for c in crops])
        secs = time.perf_counter() - t0
    print(f"## Seed's CNN: crops of the real asl video (every 2nd frame, contiguous 70/15/15 blocks "
          f"with a gap) + 120 synthetic scenes ({secs:.0f} s, {rep['epochs_run']} epochs, 1 thread)\n")
    print(f"crops per split: {json.dumps(counts)}\n")
    print("\n".join(table_iv({k: {**v, "abstained": None} for k, v in rep["table"].items() if v.get("total")})))
    real = np.array([n.startswith("video") for n in names])
    for name, m in (("real video crops", real), ("synthetic crops", ~real)):
        if m.any():
            print(f"\ntest, {name}: {m.sum()} crops, accuracy {pct(float(((p[m] >= 0.5) == y[m]).mean()))}", end="")
    print("\n")


def _labels() -> list[Path]:
    for d in LABEL_DIRS:
        files = sorted(d.glob("labels_*.json")) if d.is_dir() else []
        if files:
            return files
    return []


def _labelled_hands(files: list[Path]) -> dict[str, list[dict]]:
    """Per frame, the labelled hands: wrist (px), kind (pointing / resting / other arm), ambiguous."""
    out: dict[str, list[dict]] = {}
    for f in files:
        for frame, v in json.loads(f.read_text())["frames"].items():
            hands = out.setdefault(frame, [])
            for person in v["people"]:
                amb = bool(person.get("ambiguous"))
                for kind, arms in (("pointing", person.get("keypoints_px") if person.get("pointing") else {}),
                                   ("resting", person.get("arms_rest")), ("other arm", person.get("other_arm"))):
                    for arm, kp in (arms or {}).items():
                        if kp and "wrist" in kp:
                            hands.append({"person": person["person"], "arm": arm, "kind": kind, "ambiguous": amb,
                                          "wrist": np.asarray(kp["wrist"], float), "form": person.get("hand_form")})
    return out


def section_realsense(max_px: float = 40.0) -> None:
    import cv2

    from deixis.perception.gesture import LandmarkGestureClassifier
    from deixis.perception.mediapipe_backend import MediaPipeDetector

    files = _labels()
    if not files:
        print(f"## RealSense two people: no hand labels found in {', '.join(map(str, LABEL_DIRS))}\n")
        return
    labelled = _labelled_hands(files)
    clf = LandmarkGestureClassifier()
    clf_world = LandmarkGestureClassifier(use_world=True)
    rows: dict[tuple[str, bool], dict[str, int]] = {}
    found_first = 0
    with MediaPipeDetector(static_image_mode=True, pose=False, max_hands=4, second_pass=False) as d1, \
         MediaPipeDetector(static_image_mode=True, pose=False, max_hands=4) as d2:
        for frame, hands in sorted(labelled.items()):
            rgb = cv2.cvtColor(cv2.imread(str(REALSENSE / "color" / f"{frame}.png")), cv2.COLOR_BGR2RGB)
            det = d2.detect(rgb).hands
            first = d1.detect(rgb).hands
            taken: set[int] = set()
            for h in hands:
                key = (h["kind"], h["ambiguous"])
                r = rows.setdefault(key, {"labelled": 0, "found": 0, "found_first_pass": 0, "pointing": 0,
                                          "unclear": 0, "not_pointing": 0, "3d pointing": 0, "3d unclear": 0,
                                          "3d not_pointing": 0})
                r["labelled"] += 1
                r["found_first_pass"] += any(np.linalg.norm(x.landmarks_px[0] - h["wrist"]) <= max_px for x in first)
                dist = [np.linalg.norm(x.landmarks_px[0] - h["wrist"]) if i not in taken else np.inf
                        for i, x in enumerate(det)]
                if not dist or min(dist) > max_px:
                    continue
                i = int(np.argmin(dist))
                taken.add(i)
                r["found"] += 1
                r[clf(rgb, det[i]).label] += 1
                r["3d " + clf_world(rgb, det[i]).label] += 1
            found_first += len(first)
    print(f"## RealSense two people ({len(labelled)} frames, {sum(map(len, labelled.values()))} labelled hands "
          f"from {len(files)} label files): MediaPipe hands matched to a labelled wrist within {max_px:.0f} px, "
          f"and the landmark classifier's answer (on the image landmarks, the default; "
          f"and on the 3D world landmarks turned to face the camera, use_world=True)\n")
    print("| labelled hand | ambiguous frame | labelled | found (first pass) | found (with second pass) | "
          "pointing | unclear | not pointing | use_world: pointing / unclear / not |")
    print("|---|---|---|---|---|---|---|---|---|")
    for (kind, amb), r in sorted(rows.items(), key=lambda kv: (kv[0][0] != "pointing", kv[0])):
        print(f"| {kind} | {'yes' if amb else 'no'} | {r['labelled']} | {r['found_first_pass']} | {r['found']} | "
              f"{r['pointing']} | {r['unclear']} | {r['not_pointing']} | "
              f"{r['3d pointing']} / {r['3d unclear']} / {r['3d not_pointing']} |")
    print()


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--section", choices=["all", "landmarks", "selection", "failures", "detection", "cnn", "realsense"],
                    default="all")
    ap.add_argument("--seed", type=int, default=0, help="selection: the training seed (default 0)")
    ap.add_argument("--only", action="append", help="selection: run only the candidates whose name "
                    "contains this (repeatable)")
    args = ap.parse_args()
    print(f"machine: {machine()}\n")
    if args.section in ("all", "landmarks"):
        section_landmarks()
    if args.section == "selection":
        section_selection(args.only, args.seed)
    if args.section in ("all", "failures"):
        section_failures()
    if args.section in ("all", "detection"):
        section_detection()
    if args.section in ("all", "cnn"):
        section_cnn()
    if args.section in ("all", "realsense"):
        section_realsense()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
