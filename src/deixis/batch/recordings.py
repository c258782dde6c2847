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
import os
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from deixis.errors import InputError, OutputExistsError
from deixis.outputs.jsonl import event_line, finite_json

__all__ = ["RecordingResult", "open_source", "process_recording", "run_batch"]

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


@dataclass(frozen=True)
class RecordingResult:
    """What one recording gave (picklable: it comes back from a worker).

    Attributes:
        recording: the input as given.
        frames: frames processed; dropped: frames that could not be read or failed.
        rows: one table row per pointing ray per frame (``recording``, ``frame``, ``t`` and the
            ray's JSON fields, :func:`deixis.outputs.records.ray_to_json`).
        episodes: the JSON of every ended episode's event, with its ``recording``.
        seconds: wall time.
    """

    recording: str
    frames: int
    dropped: int
    rows: tuple[dict[str, Any], ...]
    episodes: tuple[dict[str, Any], ...]
    seconds: float


_ROW_KEYS = ("person", "arm", "ray_model", "origin", "direction", "sigma_deg", "hit", "plane", "target")


def process_recording(task: tuple[str, dict[str, Any]]) -> RecordingResult:
    """Run the pipeline on one recording (a picklable top-level function for the engines).

    A data set of stills (``source.stills``, the seed's layout) runs sample by sample, so no
    episode links two unrelated samples. A recording whose every frame failed raises
    :class:`InputError` with the first frame's reason (it is failed, not "ok").
    """
    from deixis.outputs.records import event_to_json, ray_to_json
    from deixis.pipeline import PipelineConfig
    from deixis.pipeline.files import pipeline_from_config

    spec, cfg_dict = task
    cfg_kw: dict[str, Any] = {k: (tuple(v) if k == "ray_models" else v) for k, v in cfg_dict.items()}
    cfg = PipelineConfig(**cfg_kw)
    t0 = time.perf_counter()
    rows: list[dict[str, Any]] = []
    episodes: list[dict[str, Any]] = []
    src = open_source(spec)
    n, first_error = 0, None
    try:
        with pipeline_from_config(cfg) as pipe:
            runs = ([item] for item in src) if getattr(src, "stills", False) else [src]
            for feed in runs:
                for res in pipe.run(feed):
                    if res.frame is not None and not res.error:
                        n += 1
                    elif res.error and first_error is None:
                        first_error = f"frame {res.index}: {res.error}"
                    for r in res.rays:
                        d = ray_to_json(r)
                        rows.append({"recording": spec, "frame": res.index, "t": round(res.timestamp, 6),
                                     **{k: d[k] for k in _ROW_KEYS}})
                    episodes += [{"recording": spec, **event_to_json(e)} for e in res.events
                                 if e.kind == "episode_ended"]
            dropped = pipe.frames_dropped
    finally:
        src.close()
    if n == 0 and first_error is not None:
        raise InputError(f"every frame failed ({dropped} dropped); the first: {first_error}")
    return RecordingResult(spec, n, dropped, tuple(rows), tuple(episodes), round(time.perf_counter() - t0, 3))


OUTPUTS = ("results.parquet", "results.jsonl", "episodes.jsonl", "summary.json")


def _check_previous(folder: Path, overwrite: bool) -> str | None:
    """Refuse to replace a finished batch's outputs without ``overwrite``; the leftovers of a run
    that did not finish (no summary, or one with failures) are replaced, and a note says so."""
    present = [n for n in OUTPUTS if (folder / n).exists()]
    if not present or overwrite:
        return None
    summary = folder / "summary.json"
    try:
        prev = json.loads(summary.read_text(encoding="utf-8")) if summary.is_file() else None
    except (OSError, ValueError):
        prev = None
    # summaries of older versions have no "complete": they were written only by finished runs
    if isinstance(prev, dict) and prev.get("complete", True) is True and not prev.get("failed"):
        raise OutputExistsError(f"{folder / present[0]} exists (a finished batch); pass --overwrite to replace it")
    return f"replacing the outputs of an unfinished or failed batch in {folder} ({', '.join(present)})"


def _write_atomic(path: Path, write: Any) -> None:
    """Write through a temporary file renamed into place: a failed write leaves no half file."""
    from deixis.errors import OutputWriteError

    tmp = path.with_name(f".{path.name}.tmp")
    try:
        write(tmp)
        os.replace(tmp, path)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        raise OutputWriteError(f"could not write {path}: {exc.strerror or exc}") from None


def _jsonl(items: list[dict[str, Any]]) -> Any:
    def write(p: Path) -> None:
        with p.open("w", encoding="utf-8") as fh:
            for r in items:
                fh.write(event_line(r).decode("utf-8"))
    return write


def run_batch(inputs: list[str], out: str | Path, *, config: dict[str, Any] | None = None, engine: str = "local",
              workers: int | None = None, retries: int = 1, address: str | None = None, overwrite: bool = False,
              progress: Any = None) -> dict[str, Any]:
    """Process recordings on an engine and write ``results.parquet``, ``results.jsonl``,
    ``episodes.jsonl`` and ``summary.json`` to ``out`` (the summary last; ``complete`` is False
    when SIGTERM stopped the batch, and every output then holds the recordings that finished)."""
    from deixis.batch.engine import BatchTerminated, map_tasks

    if not inputs:
        raise InputError("batch needs at least one input recording")
    folder = Path(out)
    for spec in inputs:
        if not Path(spec).exists():
            raise InputError(f"batch input {spec!r} does not exist")
    if folder.exists() and not folder.is_dir():
        raise InputError(f"--out {folder} is a file; expected a folder")
    note = _check_previous(folder, overwrite)
    if note:
        log.warning("%s", note)
    folder.mkdir(parents=True, exist_ok=True)
    cfg = dict(config or {})
    t0 = time.perf_counter()
    complete = True
    try:
        results = map_tasks(process_recording, [(s, cfg) for s in inputs], engine=engine, workers=workers,
                            retries=retries, address=address, progress=progress)
    except BatchTerminated as stop:
        results, complete = stop.results, False
    rows: list[dict[str, Any]] = []
    eps: list[dict[str, Any]] = []
    per: list[dict[str, Any]] = []
    failures: dict[str, str] = {}
    for spec, (res, why) in zip(inputs, results, strict=True):
        if res is None:
            failures[spec] = why or "failed"
            per.append({"recording": spec, "status": "failed", "reason": failures[spec]})
            continue
        rows += res.rows
        eps += res.episodes
        per.append({"recording": spec, "status": "ok", "frames": res.frames, "dropped": res.dropped,
                    "rays": len(res.rows), "episodes": len(res.episodes), "seconds": res.seconds})
    rows.sort(key=lambda r: (r["recording"], r["frame"], r["person"], r["arm"], r["ray_model"]))
    _write_atomic(folder / "results.jsonl", _jsonl(rows))
    _write_atomic(folder / "episodes.jsonl", _jsonl(eps))
    _write_atomic(folder / "results.parquet", lambda p: _write_parquet(rows, p))
    summary = {"engine": engine, "complete": complete, "inputs": len(inputs), "failed": len(failures),
               "failures": failures, "recordings": per, "rows": len(rows),
               "seconds": round(time.perf_counter() - t0, 3)}
    _write_atomic(folder / "summary.json", lambda p: p.write_text(json.dumps(finite_json(summary), indent=1, allow_nan=False, default=str)))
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
