"""The demo's first act: the real chain on a real recording, with no generator in the loop.

Real RealSense D435 frames of two people pointing (the 40 frames of
``../shared/data/realsense-two-people-pointing`` when they are there, else the 8 shipped inside
the package, :func:`sample_recording`) go through the default pipeline: MediaPipe finds both
people and their hands, the kinematic arm decision says which arms point, and the rays are
resolved against a scene fitted to the recording's own depth (:mod:`deixis.scene_fit`: the back
wall with a 3 x 2 grid of panels). It writes the scene, the per-frame results, the events,
overlays of both people with their rays and an MCAP recording with the real point cloud.

Example:
    >>> rep = run_real_demo("demo-out/real")  # doctest: +SKIP
    >>> rep["pointing_frames"], rep["episodes"]  # doctest: +SKIP
"""

from __future__ import annotations

import logging
import os
from importlib import resources
from pathlib import Path
from typing import Any

import cv2
import numpy as np

__all__ = ["run_real_demo", "sample_recording"]

log = logging.getLogger(__name__)


def sample_recording() -> Path:
    """The real D435 frames shipped in the package (8 frames, MIT, see their SOURCE.txt)."""
    return Path(str(resources.files("deixis") / "data" / "realsense_pointing"))


def _shared_recording() -> Path | None:
    env = os.environ.get("DEIXIS_SAMPLE_DATA")
    bases = [Path(env)] if env else []
    here = Path(__file__).resolve()
    bases += [up.parent / "shared" / "data" for up in here.parents]
    bases.append(Path.cwd().parent / "shared" / "data")
    for b in bases:
        cand = b / "realsense-two-people-pointing"
        if (cand / "color").is_dir() and (cand / "depth").is_dir():
            return cand
    return None


def run_real_demo(out_dir: str | Path, data: str | Path | None = None, *, mcap: bool = True) -> dict[str, Any]:
    """Run the real act (see the module docstring) into ``out_dir``; returns a summary dict."""
    import yaml

    from deixis.io.cameras import load_camera
    from deixis.io.images import read_depth
    from deixis.outputs.frames import FramesJsonlSink
    from deixis.outputs.jsonl import JsonlEventSink
    from deixis.outputs.overlay import draw_result
    from deixis.outputs.records import event_to_json
    from deixis.pipeline import Pipeline, PipelineConfig
    from deixis.scene_fit import fit_planes, panel_grid, room_planes, scene_dict, world_up
    from deixis.sources.files import ImageFolderSource
    from deixis.targets import scene_from_dict

    folder = Path(data) if data is not None else (_shared_recording() or sample_recording())
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    cam = load_camera(folder / "camera.json")
    depths = [read_depth(p, cam.depth_scale) for p in sorted((folder / "depth").glob("*.png"))]
    planes = room_planes(fit_planes(depths, cam))[0]
    walls = [p for p in planes if p.name.startswith("wall")]
    # panels on the back wall only: scene planes are unbounded, and a ray that leaves the seen
    # part of the room would "hit" panels on a side wall's far extension
    targets = panel_grid(max(walls, key=lambda p: p.inliers), cols=3, rows=2, up=world_up(cam)) if walls else []
    scene_file = out / "scene.yaml"
    scene_data = scene_dict(planes, targets)
    scene_file.write_text(yaml.safe_dump(scene_data, sort_keys=False, default_flow_style=None))
    scene = scene_from_dict(scene_data, str(scene_file))
    files: dict[str, Path] = {"scene": scene_file, "frames": out / "frames.jsonl", "events": out / "events.jsonl"}
    sinks: list[Any] = [FramesJsonlSink(files["frames"], overwrite=True),
                        JsonlEventSink(files["events"], overwrite=True)]
    if mcap:
        try:
            from deixis.outputs.foxglove import FoxgloveSink

            files["mcap"] = out / "real.mcap"
            sinks.append(FoxgloveSink(mcap_path=files["mcap"], overwrite=True, scene=scene))
        except ImportError as exc:
            log.warning("no MCAP recording: %s", exc)
    lines: list[str] = []
    episodes: list[dict[str, Any]] = []
    best: list[tuple[tuple[int, int], Any]] = []
    n = pointing = 0
    timings: list[float] = []
    try:
        with Pipeline(PipelineConfig(), scene=scene) as pipe:
            for res in pipe.run(ImageFolderSource(folder), sinks):
                episodes += [event_to_json(e) for e in res.events if e.kind == "episode_ended"]
                if res.frame is None or res.meta.get("final"):
                    continue
                n += 1
                timings.append(res.timing_ms.get("total", 0.0))
                arms = [a for a in res.arms if a.pointing]
                pointing += bool(arms)
                fused = {(r.person, r.arm): r for r in res.rays if r.model == "fused"}
                desc = ", ".join(f"person {a.person} {a.arm} arm -> "
                                 f"{(fused[(a.person, a.arm)].target or 'no target') if (a.person, a.arm) in fused else '-'}"
                                 for a in arms) or "nobody points"
                lines.append(f"frame {res.index:2d}: {len(res.people)} people, {desc}")
                rank = (-len({r.person for r in res.rays}), res.index)  # most people with a ray, then earliest
                if len(best) < 3 or rank < best[-1][0]:  # draw only frames that enter the top three
                    best = sorted([*best, (rank, draw_result(res, scene))], key=lambda x: x[0])[:3]
    finally:
        for s in sinks:
            s.close()
    for k, ((_, idx), img) in enumerate(best):
        files[f"overlay_{k + 1}"] = out / f"overlay_{idx:03d}.png"
        cv2.imwrite(str(files[f"overlay_{k + 1}"]), cv2.cvtColor(img, cv2.COLOR_RGB2BGR))
    return {"recording": str(folder), "frames": n, "pointing_frames": pointing, "lines": lines,
            "planes": [(p.name, round(100 * p.share, 1)) for p in planes], "targets": len(targets),
            "episodes": episodes, "median_ms": round(float(np.median(timings)), 1) if timings else None,
            "files": files}
