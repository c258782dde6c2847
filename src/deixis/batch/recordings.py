"""``deixis batch``: many recordings through the pipeline, one task per recording, one results
table (Parquet via pyarrow, and JSON Lines) and a per-recording summary.

A recording is an image folder, a data set in the seed's layout or a ROS bag. Each task runs
the pipeline on one recording and returns its rows (one per pointing ray per frame) and its
episodes; a task that fails is retried and, if it fails again, listed with its reason.

Example:
    >>> summary = run_batch(["rec1/", "rec2/"], "results/", engine="local")  # doctest: +SKIP
"""

from __future__ import annotations

import json
import logging
import time
from pathlib import Path
from typing import Any

from deixis.errors import InputError, OutputExistsError

__all__ = ["open_source", "process_recording", "run_batch"]

log = logging.getLogger(__name__)


def open_source(spec: str, camera: str | Path | None = None, *, start: int = 0, frames: int | None = None,
                scene: Any = None, topics: dict[str, str | None] | None = None,
                follow_symlinks: bool = False) -> Any:
    """The source a path or name stands for: ``synth``, ``realsense[:REC.bag]``, an image folder
    (``color/``, ``depth/``), a data set in the seed's layout (``annot/``) or a ROS bag (a file, a
    rosbag2 folder, or a folder of ``.mcap`` / ``.db3`` files whose ``metadata.yaml`` is missing
    after a crash: its first file is read; ``ros2 bag reindex`` rebuilds the metadata)."""
    if spec == "synth":
        from deixis.sources.synthetic import SyntheticSequenceSource

        return SyntheticSequenceSource(scene, frames=frames or 120, start=start)
    if spec == "realsense" or spec.startswith("realsense:"):
        from deixis.sources.realsense import RealSenseSource

        bag = spec.split(":", 1)[1] if ":" in spec else None
        return RealSenseSource(bag=bag) if bag else RealSenseSource()
    path = Path(spec)
    if not path.exists():
        raise InputError(f"source {spec!r}: no such file or folder (or use realsense / synth)")
    if path.is_dir() and (path / "annot").is_dir():
        from deixis.sources.files import IslSource

        return IslSource(path, camera, start=start)
    if path.is_dir() and (path / "color").is_dir():
        from deixis.sources.files import ImageFolderSource

        return ImageFolderSource(path, camera, start=start, follow_symlinks=follow_symlinks)
    if path.is_dir() and not (path / "metadata.yaml").is_file():
        files = sorted(p for p in path.iterdir() if p.suffix.lower() in (".mcap", ".db3") and p.is_file())
        if files:
            log.warning("bag folder %s has no metadata.yaml (a crashed recording?); reading %s "
                        "(ros2 bag reindex %s rebuilds the metadata)", path, files[0].name, path)
            path = files[0]
    if path.suffix.lower() in (".bag", ".db3", ".mcap") or (path.is_dir() and (path / "metadata.yaml").is_file()):
        from deixis.sources.rosbag import RosbagSource

        t = topics or {}
        return RosbagSource(path, color_topic=t.get("color"), depth_topic=t.get("depth"), info_topic=t.get("info"))
    raise InputError(f"source {spec!r}: expected an image folder (color/, depth/), a data set (annot/), "
                     f"a ROS bag (.bag, .db3, .mcap), 'realsense' or 'synth'")


def process_recording(task: tuple[str, dict[str, Any]]) -> dict[str, Any]:
    """Run the pipeline on one recording (a picklable top-level function for the engines)."""
    from deixis.pipeline import Pipeline, PipelineConfig

    spec, cfg_dict = task
    cfg = PipelineConfig(**{k: (tuple(v) if k == "ray_models" else v) for k, v in cfg_dict.items()})
    t0 = time.perf_counter()
    rows: list[dict[str, Any]] = []
    episodes: list[dict[str, Any]] = []
    src = open_source(spec)
    n = 0
    with Pipeline(cfg) as pipe:
        for res in pipe.run(src):
            if res.frame is not None:
                n += 1
            for r in res.rays:
                d = r.to_dict()
                rows.append({"recording": spec, "frame": res.index, "t": round(res.timestamp, 6),
                             "person": d["person"], "arm": d["arm"], "ray_model": d["ray_model"],
                             "origin": d["origin"], "direction": d["direction"], "sigma_deg": d["sigma_deg"],
                             "hit": d["hit"], "plane": d["plane"], "target": d["target"]})
            episodes += [{"recording": spec, **e.to_dict()} for e in res.events if e.kind == "episode_ended"]
        dropped = pipe.frames_dropped
    src.close()
    return {"recording": spec, "frames": n, "dropped": dropped, "rows": rows, "episodes": episodes,
            "seconds": round(time.perf_counter() - t0, 3)}


def run_batch(inputs: list[str], out: str | Path, *, config: dict[str, Any] | None = None, engine: str = "local",
              workers: int | None = None, retries: int = 1, address: str | None = None, overwrite: bool = False,
              progress: Any = None) -> dict[str, Any]:
    """Process recordings on an engine and write ``results.parquet``, ``results.jsonl``,
    ``episodes.jsonl`` and ``summary.json`` to ``out``."""
    from deixis.batch.engine import map_tasks

    if not inputs:
        raise InputError("batch needs at least one input recording")
    folder = Path(out)
    for name in ("results.parquet", "results.jsonl", "summary.json"):
        if (folder / name).exists() and not overwrite:
            raise OutputExistsError(f"{folder / name} exists; pass --overwrite to replace it")
    for spec in inputs:
        if not Path(spec).exists():
            raise InputError(f"batch input {spec!r} does not exist")
    folder.mkdir(parents=True, exist_ok=True)
    cfg = dict(config or {})
    t0 = time.perf_counter()
    results = map_tasks(process_recording, [(s, cfg) for s in inputs], engine=engine, workers=workers,
                        retries=retries, address=address, progress=progress)
    rows: list[dict[str, Any]] = []
    eps: list[dict[str, Any]] = []
    per: list[dict[str, Any]] = []
    failures: dict[str, str] = {}
    for spec, (res, why) in zip(inputs, results, strict=True):
        if res is None:
            failures[spec] = why or "failed"
            per.append({"recording": spec, "status": "failed", "reason": failures[spec]})
            continue
        rows += res["rows"]
        eps += res["episodes"]
        per.append({"recording": spec, "status": "ok", "frames": res["frames"], "dropped": res["dropped"],
                    "rays": len(res["rows"]), "episodes": len(res["episodes"]), "seconds": res["seconds"]})
    rows.sort(key=lambda r: (r["recording"], r["frame"], r["person"], r["arm"], r["ray_model"]))
    with (folder / "results.jsonl").open("w", encoding="utf-8") as fh:
        for r in rows:
            fh.write(json.dumps(r) + "\n")
    with (folder / "episodes.jsonl").open("w", encoding="utf-8") as fh:
        for e in eps:
            fh.write(json.dumps(e, default=str) + "\n")
    _write_parquet(rows, folder / "results.parquet")
    summary = {"engine": engine, "inputs": len(inputs), "failed": len(failures), "failures": failures,
               "recordings": per, "rows": len(rows), "seconds": round(time.perf_counter() - t0, 3)}
    (folder / "summary.json").write_text(json.dumps(summary, indent=1))
    return summary


def _write_parquet(rows: list[dict[str, Any]], path: Path) -> None:
    from deixis._deps import require

    pa = require("pyarrow", "batch")
    pq = require("pyarrow.parquet", "batch")
    cols = ["recording", "frame", "t", "person", "arm", "ray_model", "origin", "direction", "sigma_deg", "hit",
            "plane", "target"]
    table = pa.table({c: [r.get(c) for r in rows] for c in cols}) if rows else pa.table(
        {c: pa.array([], type=pa.string()) for c in cols})
    pq.write_table(table, path)
