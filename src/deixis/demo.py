"""The demo: the main job on the embedded default, with no camera and no downloads.

It renders a short synthetic sequence of people pointing (seeded), runs the estimation chain on
every frame and reports per-frame results, an accuracy summary against the generator's ground
truth and an overlay image. Later stages of the pipeline add themselves here as they land.

Example:
    >>> report = run_demo("demo-out", frames=4)  # doctest: +SKIP
    >>> report.summary["mean_axis_error_deg"]  # doctest: +SKIP
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from deixis.estimate import estimate_hand_direction
from deixis.synth import render_pointing_scene
from deixis.viz.overlay import draw_box, draw_direction, put_label

__all__ = ["DemoReport", "run_demo"]

log = logging.getLogger(__name__)


@dataclass
class DemoReport:
    """What the demo did: per-frame rows, a summary and the files it wrote."""

    rows: list[dict[str, Any]] = field(default_factory=list)
    summary: dict[str, Any] = field(default_factory=dict)
    files: dict[str, Path] = field(default_factory=dict)


def _axis_error_deg(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.degrees(np.arccos(np.clip(abs(float(a @ b)), 0.0, 1.0))))


def _signed_error_deg(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.degrees(np.arccos(np.clip(float(a @ b), -1.0, 1.0))))


def run_demo(out_dir: str | Path = "deixis-demo", frames: int = 12, seed: int = 2024,
             method: str | None = None) -> DemoReport:
    """Render ``frames`` synthetic frames, estimate every pointing hand, write an overlay.

    Args:
        out_dir: folder for the outputs (created).
        frames: number of frames (bands cycle close / far / distant).
        seed: the generator's seed.
        method: direction method name (default: the library default).
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    report = DemoReport()
    bands = ("close", "far", "distant")
    best_overlay = None
    t_start = time.perf_counter()
    for i in range(frames):
        band = bands[i % 3]
        sample = render_pointing_scene(seed=seed + i, band=band)
        truth = sample.truth
        hand = truth.hand
        row: dict[str, Any] = {"frame": i, "band": band, "form": hand.form,
                               "distance_m": round(hand.distance_m, 3)}
        if hand.hand_box is None:
            row.update(status="failed", reason="the pointing hand is not visible")
            report.rows.append(row)
            continue
        res = estimate_hand_direction(sample.frame, hand.hand_box, human_box=truth.person_box,
                                      method=method)
        est = res.estimate
        row.update(status=est.status, reason=est.reason, time_ms=round(res.timing_ms["total"], 3))
        if est.ok:
            row.update(
                direction=[round(float(x), 4) for x in est.direction],
                axis_error_deg=round(_axis_error_deg(est.direction, hand.direction), 2),
                error_deg=round(_signed_error_deg(est.direction, hand.direction), 2),
                bound_deg=round(float(est.bound_deg), 2),
            )
            if best_overlay is None and band == "close":
                img = sample.frame.color.copy()
                draw_box(img, hand.hand_box, (0, 255, 0), "hand")
                if truth.person_box is not None:
                    draw_box(img, truth.person_box, (255, 255, 0), "person")
                intr = sample.frame.camera.intrinsics
                draw_direction(img, intr, est.origin, hand.direction, 0.3, (40, 40, 255))
                draw_direction(img, intr, est.origin, est.direction, 0.3, (255, 40, 40))
                put_label(img, f"estimate (red) vs truth (blue): {row['axis_error_deg']:.1f} deg",
                          (10, 20))
                best_overlay = img
        report.rows.append(row)
    ok = [r for r in report.rows if r["status"] == "ok"]
    errs = np.array([r["axis_error_deg"] for r in ok]) if ok else np.zeros(0)
    report.summary = {
        "frames": frames,
        "estimated": len(ok),
        "failed": frames - len(ok),
        "mean_axis_error_deg": round(float(errs.mean()), 2) if ok else None,
        "median_axis_error_deg": round(float(np.median(errs)), 2) if ok else None,
        "within_20_deg": round(float(np.mean(errs <= 20)), 3) if ok else None,
        "median_time_ms": round(float(np.median([r["time_ms"] for r in ok])), 3) if ok else None,
        "wall_time_s": round(time.perf_counter() - t_start, 2),
    }
    if best_overlay is not None:
        path = out / "overlay.png"
        cv2.imwrite(str(path), cv2.cvtColor(best_overlay, cv2.COLOR_RGB2BGR))
        report.files["overlay"] = path
    log.info("demo finished: %s", report.summary)
    return report
