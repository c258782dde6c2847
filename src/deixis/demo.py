"""The demo: the main job on the embedded default, with no camera and no downloads.

1. **Real**: the real chain on a real RealSense recording of two people pointing
   (:mod:`deixis.demo_real`: MediaPipe, the arm decision, rays, a scene fitted to the
   recording's depth; the full recording from ``../shared/data`` when present, else the frames
   shipped in the package), written to ``OUT/real/``. The embedded MediaPipe detector and the
   landmark gesture classifier also run on the real sample photos (``hands.jpg``, ``pose.jpg``
   from ``../shared/data/tfjs-hands-pose`` or ``$DEIXIS_SAMPLE_DATA``) when they are present.
2. **Synthetic** (clearly a second act): a synthetic sequence of a person pointing at wall and ceiling panels and at a cup is rendered
   and streamed through the full pipeline (the generator's boxes and keypoints stand in for the
   detector, which finds nothing in these renders): hand geometry, skeleton and fused rays, the
   scene, episodes and events.
3. It prints the events and an accuracy summary against the generator's truth, and writes an
   overlay image, an error plot, the events (JSON Lines) and an MCAP recording for Foxglove.

Example:
    >>> report = run_demo("demo-out")  # doctest: +SKIP
"""

from __future__ import annotations

import logging
import os
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import cv2
import numpy as np

__all__ = ["DemoReport", "run_demo"]

log = logging.getLogger(__name__)

RAY_MODELS = ("fused", "hand_geometry", "shoulder_wrist", "eye_fingertip")


@dataclass
class DemoReport:
    """What the demo did."""

    photos: list[dict[str, Any]] = field(default_factory=list)
    real: dict[str, Any] = field(default_factory=dict)
    events: list[dict[str, Any]] = field(default_factory=list)
    summary: dict[str, Any] = field(default_factory=dict)
    files: dict[str, Path] = field(default_factory=dict)


def _sample_data() -> Path:
    env = os.environ.get("DEIXIS_SAMPLE_DATA")
    if env:
        return Path(env)
    here = Path(__file__).resolve()
    for up in here.parents:
        cand = up.parent / "shared" / "data"
        if cand.is_dir():
            return cand
    return Path.cwd().parent / "shared" / "data"


def _photos(report: DemoReport) -> None:
    folder = _sample_data() / "tfjs-hands-pose"
    photos = [folder / n for n in ("hands.jpg", "pose.jpg") if (folder / n).is_file()]
    if not photos:
        report.photos.append({"note": f"no sample photos at {folder}; skipped the MediaPipe step"})
        return
    try:
        from deixis.perception import associate, get_detector, get_gesture_classifier
    except ImportError as exc:  # pragma: no cover - mediapipe is in the demo extra
        report.photos.append({"note": f"MediaPipe not available ({exc})"})
        return
    from deixis.io.images import read_color

    det = get_detector("mediapipe", static_image_mode=True)
    clf = get_gesture_classifier("landmarks")
    try:
        for p in photos:
            img = read_color(p)
            d = associate(det.detect(img))
            report.photos.append({
                "image": p.name, "hands": [(h.handedness, clf(img, h).label) for h in d.hands],
                "people": len(d.people), "keypoints": sum(len(x.keypoints_px) for x in d.people),
                "ms": round(d.timing_ms.get("total", 0.0), 1)})
    finally:
        det.close()


def _angle(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.degrees(np.arccos(np.clip(a @ b, -1.0, 1.0))))


def run_demo(out_dir: str | Path = "deixis-demo", frames: int = 170, seed: int = 2024,
             mcap: bool = True, real: bool = True, data: str | Path | None = None) -> DemoReport:
    """Run the demo (see the module docstring); returns a report and writes into ``out_dir``."""
    from deixis.outputs.jsonl import JsonlEventSink
    from deixis.outputs.overlay import draw_result
    from deixis.outputs.records import event_to_json
    from deixis.pipeline import Pipeline, PipelineConfig
    from deixis.sources.synthetic import SyntheticSequenceSource, demo_scene

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    report = DemoReport()
    t_start = time.perf_counter()
    if real:
        from deixis.demo_real import run_real_demo

        report.real = run_real_demo(out / "real", data, mcap=mcap)
        report.files.update({f"real_{k}": v for k, v in report.real.pop("files").items()})
    _photos(report)
    scene = demo_scene()
    scene_file = out / "scene.yaml"
    _write_scene(scene, scene_file)
    source = SyntheticSequenceSource(scene, frames=frames, seed=seed)
    cfg = PipelineConfig(detector="truth", gesture="truth", ray_models=RAY_MODELS, scene=str(scene_file))
    sinks: list[Any] = [JsonlEventSink(out / "events.jsonl", overwrite=True)]
    report.files["events"] = out / "events.jsonl"
    if mcap:
        try:
            from deixis.outputs.foxglove import FoxgloveSink

            sinks.append(FoxgloveSink(mcap_path=out / "demo.mcap", overwrite=True, scene=scene))
            report.files["mcap"] = out / "demo.mcap"
        except ImportError as exc:
            log.warning("no MCAP recording: %s", exc)
    errors: dict[str, list[tuple[float, float]]] = {m: [] for m in RAY_MODELS}
    best, best_score = None, -1.0
    timings: list[float] = []
    with Pipeline(cfg, scene=scene) as pipe:
        for res in pipe.run(source, sinks):
            for ev in res.events:
                if ev.kind != "heartbeat" and ev.kind != "episode_updated":
                    report.events.append(event_to_json(ev))
            if res.frame is None:
                continue
            timings.append(res.timing_ms.get("total", 0.0))
            hands_truth = res.meta.get("hands_truth", ())
            for r in res.rays:
                truth = next((h for h in hands_truth if h.arm == r.arm), None)
                if truth is not None:
                    errors[r.model].append((res.timestamp, _angle(r.direction, truth.direction_world)))
            # the overlay shows a frame in the middle of a gesture (the arm held up)
            phases = [t["phase"] for t in res.meta.get("truth", [])]
            score = (1.0 - min(abs(ph - 0.5) for ph in phases)) if phases and res.rays else -1.0
            if score > best_score:
                best, best_score = draw_result(res, scene), score
    for s in sinks:
        s.close()
    # accuracy: episodes against the schedule, ray directions against the finger
    ended = [e for e in report.events if e["event"] == "episode_ended"]
    correct = 0
    for e in ended:
        mid = int(round(0.5 * (e["t_start"] + e.get("t_end", e["t_start"])) * source.fps))
        truth = [t["target"] for t in source.truth_at(mid)]
        e["true_target"] = truth[0] if truth else None
        correct += e["target"] == e["true_target"]
    report.summary = {
        "frames": frames, "gestures": len(source.gestures), "episodes": len(ended),
        "episodes_correct_target": correct,
        "median_ray_error_deg": {m: (round(float(np.median([x for _, x in v])), 2) if v else None)
                                 for m, v in errors.items()},
        "median_pipeline_ms": round(float(np.median(timings)), 2) if timings else None,
        "wall_time_s": 0.0,
    }
    if best is not None:
        report.files["overlay"] = out / "overlay.png"
        cv2.imwrite(str(report.files["overlay"]), cv2.cvtColor(best, cv2.COLOR_RGB2BGR))
    plot = _plot(errors, out / "ray_errors.png")
    if plot is not None:
        report.files["plot"] = plot
    report.summary["wall_time_s"] = round(time.perf_counter() - t_start, 1)
    return report


def _write_scene(scene: Any, path: Path) -> None:
    import yaml

    data = {"planes": [{"name": p.name, "point": p.point.tolist(), "normal": p.normal.tolist()} for p in scene.planes],
            "targets": [{"id": t.id, "center": t.center.tolist(),
                         **({"plane": t.plane, "size": list(t.size)} if t.plane else {})} for t in scene.targets]}
    path.write_text(yaml.safe_dump(data, sort_keys=False))


def _plot(errors: dict[str, list[tuple[float, float]]], path: Path) -> Path | None:
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return None
    from deixis.outputs.overlay import ray_color_hex

    fig, ax = plt.subplots(figsize=(7, 4))
    for m, v in errors.items():
        if v:
            t, e = zip(*v, strict=True)
            ax.plot(t, e, ".", ms=3, label=m, color=ray_color_hex(m))
    ax.set_xlabel("time (s)")
    ax.set_ylabel("angle to the true finger direction (deg)")
    ax.set_ylim(0, 60)
    ax.set_title("deixis demo: per-frame ray error")
    if any(errors.values()):
        ax.legend()
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
