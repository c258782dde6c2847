"""The whole chain on the real RealSense D435 recording, against the hand labels.

    python benchmarks/bench_real.py [--data ../shared/data/realsense-two-people-pointing]
                                    [--labels benchmarks/labels/realsense-two-people-pointing]
                                    [--json OUT.json] [--runs 3] [--write-readme [--no-speed]]

Prints, per person and frame (ambiguous labels left out), for the default pipeline (``deixis run``
with no options: MediaPipe in video mode, the kinematic arm decision) and for the issue's
30-line baseline (MediaPipe Pose in static mode + depth; an arm points when its elbow bends less
than 35 deg and shoulder->wrist is more than 35 deg from shoulder->hip): pointing frames found,
with the right arm, false alarms; then the rays' angles to the manual 3D arm and finger rays
(median and 90th percentile), and the pipeline's speed and per-stage latency on these frames.
Figures are given for frames 00020-00039, 00040-00059 and all, and for all with the ambiguous
labels counted by the labellers' best guess. The decision's thresholds were set while looking at
this recording's arm features (it is the only real labelled recording here), so these figures
are not from held-out data.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from deixis.evaluation.real import angle_deg, load_labels, manual_rays, match_people  # noqa: E402
from deixis.io.images import read_color, read_depth  # noqa: E402

BLOCKS = {"00020-00039": range(20, 40), "00040-00059": range(40, 60)}


def _default_data() -> Path:
    base = Path(os.environ.get("DEIXIS_SAMPLE_DATA", ROOT.parent / "shared" / "data"))
    return base / "realsense-two-people-pointing"


# --------------------------------------------------------------------------------------------
def baseline(data: Path, names: list[str]) -> dict[str, list[dict]]:
    """The issue's baseline: static MediaPipe Pose (both people), depth at each joint, the rule."""
    from deixis.io.cameras import load_camera
    from deixis.lift import lift_keypoints
    from deixis.perception.mediapipe_backend import _mp
    from deixis.perception.mediapipe_people import MultiPersonPose

    cam = load_camera(data / "camera.json")
    pose = MultiPersonPose(max_people=2, static_image_mode=True, mp=_mp())
    out: dict[str, list[dict]] = {}
    for name in names:
        rgb = read_color(data / "color" / f"{name}.png")
        depth = read_depth(data / "depth" / f"{name}.png", cam.depth_scale)
        people = []
        for p in pose.process(rgb):
            sk = lift_keypoints(p.keypoints_px, depth, cam, visibility=p.visibility, limbs=False)
            j = sk.joints_cam
            arms = []
            for arm in ("left", "right"):
                s, e, w, hip = (j.get(f"{arm}_{k}") for k in ("shoulder", "elbow", "wrist", "hip"))
                if s is None or e is None or w is None or hip is None:
                    continue
                bend = angle_deg(e - s, w - e)
                away = angle_deg(w - s, hip - s)
                if bend < 35 and away > 35:
                    arms.append({"arm": arm, "rays": {"shoulder_wrist": (w - s) / np.linalg.norm(w - s)}})
            people.append({"box": p.box, "arms": arms})
        out[name] = people
    pose.close()
    return out


def pipeline(data: Path, names: list[str], config: object = None) -> tuple[dict[str, list[dict]], dict]:
    """``deixis run`` with its defaults on the recording (an image folder source)."""
    from deixis.lift import lift_keypoints
    from deixis.pipeline import Pipeline, PipelineConfig
    from deixis.sources.base import prefetch
    from deixis.sources.files import ImageFolderSource

    src = prefetch(iter(ImageFolderSource(data)))  # as `deixis run` reads files: decoded ahead in a thread
    out: dict[str, list[dict]] = {}
    timing: dict[str, list[float]] = {}
    stamps: list[float] = []  # when each frame's result came out
    t0, c0 = time.perf_counter(), time.process_time()
    results = []
    with Pipeline(config or PipelineConfig()) as pipe:
        for res in pipe.run(src):  # only the pipeline is timed: the scoring's own work comes after
            if not res.meta.get("final") and res.frame is not None:
                results.append(res)
                stamps.append(time.perf_counter())
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0  # cpu: every thread of the process
    n = len(results)
    for name, res in zip(names, results, strict=False):
        ids = list(res.person_ids)
        people = []
        for k, p in enumerate(res.people):
            pid = ids[k]
            arms = []
            for a in res.arms:
                if a.person == pid and a.pointing:
                    rays = {r.model: r.direction_cam for r in res.rays if r.person == pid and r.arm == a.arm}
                    arms.append({"arm": a.arm, "rays": rays, "why": a.why})
            sk = res.skeletons.get(pid)
            chain = sk.joints_cam if sk is not None else {}
            flat = lift_keypoints({k: v for k, v in p.keypoints_px.items() if k in chain}, res.frame.depth_z,
                                  res.frame.camera, limbs=False).joints_cam
            people.append({"box": p.box, "arms": arms, "joints": {"limb chain": chain, "each on its own": flat},
                           "why": {a.arm: a.why for a in res.arms if a.person == pid}})
        out[name] = people
        for k, v in res.timing_ms.items():
            timing.setdefault(k, []).append(v)
    steady = (len(stamps) - 6) / (stamps[-1] - stamps[5]) if len(stamps) > 6 else math.nan
    return out, {"frames": n, "wall_s": wall, "timing": timing, "steady_fps": steady, "cpu_ms_per_frame": 1e3 * cpu / max(n, 1)}


# --------------------------------------------------------------------------------------------
def image_angle_deg(cam, origin: np.ndarray, a: np.ndarray, b: np.ndarray, length: float = 0.1) -> float:
    """Angle between two camera-frame directions from ``origin`` as drawn in the image."""
    from deixis.camera import project_points

    p0, pa, pb = project_points(np.array([origin, origin + length * a, origin + length * b]), cam.intrinsics)
    return angle_deg(pa - p0, pb - p0)


def score(labels: dict, results: dict[str, list[dict]], data: Path, frames: range, ambiguous: bool = False) -> dict:
    from deixis.io.cameras import load_camera

    cam = load_camera(data / "camera.json")
    found = arm_ok = pos = neg = fa = arm_neg = arm_fa = 0
    misses: list[str] = []
    alarms: list[str] = []
    wrong_arm: list[str] = []
    ang: dict[str, dict[str, list[float]]] = {}
    lift_err: dict[str, dict[str, list[float]]] = {}
    for name, labs in labels.items():
        if int(name) not in frames or name not in results:
            continue
        dets = results[name]
        match = match_people(labs, [d["box"] for d in dets])
        depth = None
        for i, lab in enumerate(labs):
            if lab.ambiguous and not ambiguous:
                continue
            d = dets[match[i]] if i in match else {"arms": []}
            said = [a["arm"] for a in d["arms"]]
            for arm in ("left", "right"):  # every arm that does not point is a negative
                if arm not in lab.arms:
                    arm_neg += 1
                    if arm in said:
                        arm_fa += 1
                        alarms.append(f"{name} {lab.person} {arm} arm")
            if lab.pointing:
                pos += 1
                if said:
                    found += 1
                    if any(a in lab.arms for a in said):
                        arm_ok += 1
                    else:
                        wrong_arm.append(f"{name} {lab.person}")
                else:
                    misses.append(f"{name} {lab.person}")
                if depth is None:
                    depth = read_depth(data / "depth" / f"{name}.png", cam.depth_scale)
                manual = manual_rays(lab, depth, cam)
                for arm, mr in manual.items():  # 3D joints against the labelled joints lifted
                    for how, joints in d.get("joints", {}).items():
                        for j in ("shoulder", "elbow", "wrist"):
                            a, b = joints.get(f"{arm}_{j}"), mr["joints"].get(f"{arm}_{j}")
                            if a is not None and b is not None:
                                lift_err.setdefault(how, {}).setdefault(j, []).append(float(np.linalg.norm(a - b)))
                for a in d["arms"]:
                    m = manual.get(a["arm"])
                    if m is None:
                        continue
                    for model, vec in a["rays"].items():
                        if vec is None:
                            continue
                        for kind in ("arm", "finger"):
                            if m[kind] is not None:
                                ang.setdefault(model, {}).setdefault(kind, []).append(angle_deg(vec, m[kind][1]))
                                # the same in the image: exact from the labelled pixels, free of
                                # the sensor's depth at a 4-pixel-wide finger
                                ang[model].setdefault(f"{kind}_image", []).append(
                                    image_angle_deg(cam, m[kind][0], vec, m[kind][1]))
            else:
                neg += 1
                if said:
                    fa += 1
    return {"positives": pos, "found": found, "arm_right": arm_ok, "negatives": neg, "false_alarms": fa,
            "recall": found / pos if pos else math.nan, "false_alarm_rate": fa / neg if neg else math.nan,
            "arm_negatives": arm_neg, "arm_false_alarms": arm_fa,
            "arm_false_alarm_rate": arm_fa / arm_neg if arm_neg else math.nan,
            "misses": misses, "alarms": alarms, "wrong_arm": wrong_arm,
            "angles": {m: {k: {"n": len(v), "median": float(np.median(v)), "p90": float(np.percentile(v, 90))}
                           for k, v in kinds.items()} for m, kinds in ang.items()},
            "lift_error_m": {h: {j: {"n": len(v), "median": float(np.median(v)), "p90": float(np.percentile(v, 90))}
                                 for j, v in js.items()} for h, js in lift_err.items()}}


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", type=Path, default=_default_data())
    ap.add_argument("--labels", type=Path, default=ROOT / "benchmarks" / "labels" / "realsense-two-people-pointing")
    ap.add_argument("--json", type=Path, default=None)
    ap.add_argument("--runs", type=int, default=1, help="pipeline runs for the speed figure (median)")
    ap.add_argument("--write-readme", action="store_true",
                    help="replace the README's bench_real blocks (decisions, rays, lift, speed) with this run's")
    ap.add_argument("--no-speed", action="store_true", help="with --write-readme: keep the README's speed block")
    args = ap.parse_args(argv)
    if not (args.data / "color").is_dir():
        sys.exit(f"no recording at {args.data} (set DEIXIS_SAMPLE_DATA or --data)")
    labels = load_labels(args.labels)
    names = sorted(p.stem for p in (args.data / "color").glob("*.png"))
    runs = [pipeline(args.data, names) for _ in range(max(args.runs, 1))]
    ours, speed = runs[0]
    base = baseline(args.data, names)
    from _common import machine

    load = os.getloadavg()[0]
    report: dict = {"machine": f"{machine()}, load {load:.1f} when started"}
    blocks = dict(BLOCKS, all=range(0, 100000))
    for label, res in (("deixis defaults", ours), ("baseline", base)):
        report[label] = {b: score(labels, res, args.data, fr) for b, fr in blocks.items()}
        report[label]["all, ambiguous included"] = score(labels, res, args.data, blocks["all"], ambiguous=True)
    fps = [r[1]["frames"] / r[1]["wall_s"] for r in runs]
    steady = [float(np.median(r[1]["timing"]["total"][5:])) for r in runs]  # after the graphs' start-up
    report["speed"] = {"fps_median": float(np.median(fps)), "runs": len(runs), "frames": speed["frames"],
                       "steady_ms": float(np.median(steady)),
                       "steady_fps": float(np.median([r[1]["steady_fps"] for r in runs])),
                       "cpu_ms_per_frame": float(np.median([r[1]["cpu_ms_per_frame"] for r in runs])),
                       "stages_ms": {k: {"median": float(np.median(v)), "p99": float(np.percentile(v, 99))}
                                     for k, v in speed["timing"].items()}}
    _print(report)
    if args.write_readme:
        only = tuple(k for k in BLOCK_TABLES if not (k == "speed" and args.no_speed))
        print("README.md updated" if write_readme(report, only=only) else "README.md already up to date")
    if args.json:
        args.json.write_text(json.dumps(report, indent=1))
    return report


def decision_table(rep: dict) -> list[str]:
    out = ["| configuration | frames | pointing found | with the right arm | false alarms (people) | "
           "false alarms (arms that do not point) |", "|---|---|---|---|---|---|"]
    for label in ("deixis defaults", "baseline"):
        for b, s in rep[label].items():
            if label == "baseline" and b in BLOCKS:
                continue
            fa = f"{100 * s['false_alarm_rate']:.0f}%" if s["negatives"] else "-"
            out.append(f"| {label} | {b} | {s['found']} / {s['positives']} ({100 * s['recall']:.0f}%) | "
                       f"{s['arm_right']} / {s['found']} | {s['false_alarms']} / {s['negatives']} ({fa}) | "
                       f"{s['arm_false_alarms']} / {s['arm_negatives']} ({100 * s['arm_false_alarm_rate']:.0f}%) |")
    return out


def ray_table(rep: dict) -> list[str]:
    out = ["| configuration | ray model | to the arm ray | to the finger ray | in the image: to the arm | "
           "to the finger |", "|---|---|---|---|---|---|"]
    for label in ("deixis defaults", "baseline"):
        for m, kinds in sorted(rep[label]["all"]["angles"].items()):
            cells = [f"{k['median']:.1f}° / {k['p90']:.1f}° ({k['n']})" if (k := kinds.get(x)) else "-"
                     for x in ("arm", "finger", "arm_image", "finger_image")]
            out.append(f"| {label} | `{m}` | " + " | ".join(cells) + " |")
    return out


def lift_table(rep: dict) -> list[str]:
    out = ["| lifting | shoulder | elbow | wrist |", "|---|---|---|---|"]
    for how, js in rep["deixis defaults"]["all"]["lift_error_m"].items():
        cells = [f"{100 * v['median']:.1f} / {100 * v['p90']:.1f} cm ({v['n']})" if (v := js.get(j)) else "-"
                 for j in ("shoulder", "elbow", "wrist")]
        out.append(f"| {how} | " + " | ".join(cells) + " |")
    return out


def speed_table(rep: dict) -> list[str]:
    sp = rep["speed"]
    out = [f"{sp['steady_fps']:.1f} frames per second once running (results per second of wall time over "
           f"frames 6-{sp['frames']}; a frame's latency, detect and the later stages: median "
           f"{sp['steady_ms']:.1f} ms); {sp['fps_median']:.1f} frames per second over the whole run including "
           f"MediaPipe's start-up (median of {sp['runs']} run(s) of {sp['frames']} frames; "
           f"{sp['cpu_ms_per_frame']:.0f} ms of CPU per frame over all threads, start-up and decoding included; "
           f"{rep['machine']})", "",
           "| stage | median ms | p99 ms |", "|---|---|---|"]
    out += [f"| {k} | {v['median']:.2f} | {v['p99']:.2f} |" for k, v in sp["stages_ms"].items()]
    return out


BLOCK_TABLES = {"decisions": decision_table, "rays": ray_table, "lift": lift_table, "speed": speed_table}


def write_readme(rep: dict, readme: Path = ROOT / "README.md", only: tuple[str, ...] = tuple(BLOCK_TABLES)) -> bool:
    """Replace the README's ``<!-- bench_real NAME -->`` blocks with this run's tables."""
    import re

    text = readme.read_text(encoding="utf-8")
    new = text
    for name in only:
        start, end = f"<!-- bench_real {name} -->", f"<!-- /bench_real {name} -->"
        body = "\n".join(BLOCK_TABLES[name](rep))
        pat = re.compile(re.escape(start) + r"\n(?:.*?\n)?" + re.escape(end), re.S)
        if not pat.search(new):
            raise SystemExit(f"README.md has no {start} ... {end} block")
        new = pat.sub(lambda _m: f"{start}\n{body}\n{end}", new)
    if new != text:
        readme.write_text(new, encoding="utf-8")
    return new != text


def _print(rep: dict) -> None:
    print("Pointing decisions per person and frame (ambiguous labels left out)")
    print("\n".join(decision_table(rep)))
    print("\nRays against the manual 3D rays (all frames): median / 90th percentile (n)")
    print("\n".join(ray_table(rep)))
    print("\nDetected joints lifted to 3D against the labelled joints lifted (pointing arms): median / p90 (n)")
    print("\n".join(lift_table(rep)))
    for label in ("deixis defaults", "baseline"):
        s = rep[label]["all"]
        print(f"\n{label}: missed {s['misses']}; false alarms {s['alarms']}; wrong arm {s['wrong_arm']}")
    print("\nSpeed")
    print("\n".join(speed_table(rep)))


if __name__ == "__main__":
    main()
