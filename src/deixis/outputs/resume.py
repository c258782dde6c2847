"""``deixis run --resume``: continuing an interrupted event log safely.

A new log's first line is a header::

    {"event": "log_started", "deixis": "0.1.0", "source": {...}, "config_sha256": "..."}

``source`` identifies the input (its resolved path, kind, item count and a digest of its frame
names) and ``config_sha256`` the pipeline configuration. Resuming:

1. refuses a file whose first line is not such a header (an unrelated file is never modified),
   and a header whose source or configuration differ from this run's;
2. finds the last heartbeat whose frame's events are all written (a heartbeat is the last event
   of its frame) and cuts everything after it, so events of later frames are never written twice,
   also when heartbeats come only every N frames;
3. ends the episodes that were open at the cut explicitly (``episode_ended`` with
   ``"interrupted": true``) and continues the episode numbering after the highest id in the log.

The file is locked by the sink for the whole run (see :mod:`deixis.outputs.jsonl`).
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from deixis.errors import InputError

__all__ = ["ResumeState", "apply_resume", "config_digest", "log_header", "read_log", "source_identity"]

HEADER_EVENT = "log_started"


def config_digest(cfg: Any) -> str:
    """SHA-256 of the configuration (a dataclass or mapping), independent of key order."""
    d = asdict(cfg) if hasattr(cfg, "__dataclass_fields__") else dict(cfg)
    return hashlib.sha256(json.dumps(d, sort_keys=True, default=str).encode()).hexdigest()


def source_identity(spec: str, source: Any) -> dict[str, Any]:
    """What identifies an input: its resolved path (or name), kind, item count and name digest."""
    p = Path(spec)
    ident: dict[str, Any] = {"spec": str(p.resolve()) if p.exists() else spec, "kind": type(source).__name__}
    names = getattr(source, "names", None) or getattr(source, "ids", None)
    if names is not None:
        ident["items"] = len(names)
        ident["names_sha256"] = hashlib.sha256("\n".join(map(str, names)).encode()).hexdigest()[:16]
    else:
        total = getattr(source, "frames", None)
        if isinstance(total, int):
            ident["items"] = total
        if p.is_file():
            ident["bytes"] = p.stat().st_size
    return ident


def log_header(spec: str, source: Any, cfg: Any) -> dict[str, Any]:
    """The first line of a new event log."""
    from deixis import __version__

    return {"event": HEADER_EVENT, "deixis": __version__, "source": source_identity(spec, source),
            "config_sha256": config_digest(cfg)}


@dataclass
class ResumeState:
    """What an interrupted log says: where to go on and what to repair."""

    header: dict[str, Any]
    start: int  # the first frame to process
    cut: int  # byte offset after the last complete frame
    size: int  # the file's size now
    next_episode: int
    open_episodes: dict[int, dict[str, Any]] = field(default_factory=dict)
    last_t: float = 0.0


def read_log(path: Path) -> ResumeState:
    """Read an event log without changing it; raises InputError for a file that is not one."""
    if not path.is_file():
        raise InputError(f"--resume needs the --events file of the interrupted run; {path} is not a file")
    raw = path.read_bytes()
    first, _, _ = raw.partition(b"\n")
    try:
        header = json.loads(first.decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError, RecursionError):
        header = None
    if not isinstance(header, dict) or header.get("event") != HEADER_EVENT:
        raise InputError(f"--resume: {path} line 1 is not a deixis event-log header ({HEADER_EVENT}); "
                         f"refusing to continue a file deixis did not start (it is left unchanged)")
    cut, start, last_t = len(first) + 1, 0, 0.0
    episodes: dict[int, dict[str, Any]] = {}
    open_at_cut: dict[int, dict[str, Any]] = {}
    top = -1
    offset = len(first) + 1
    for line in raw[offset:].split(b"\n"):
        end = offset + len(line) + 1
        if end > len(raw):  # a torn last line (no newline): not part of any complete frame
            break
        offset = end
        try:
            e = json.loads(line)
        except (UnicodeDecodeError, json.JSONDecodeError, RecursionError):
            break
        if not isinstance(e, dict):
            break
        kind = e.get("event")
        ep = e.get("episode")
        if isinstance(ep, int) and isinstance(kind, str) and kind.startswith("episode_"):
            top = max(top, ep)
            if kind == "episode_ended":
                episodes.pop(ep, None)
            else:
                episodes[ep] = e
        if kind == "heartbeat" and isinstance(e.get("frame"), int):
            cut, start = offset, e["frame"] + 1
            last_t = float(e.get("t") or 0.0)
            open_at_cut = dict(episodes)
    return ResumeState(header, start, cut, len(raw), top + 1, open_at_cut, last_t)


def check_header(state: ResumeState, spec: str, source: Any, cfg: Any, path: Path) -> None:
    """Refuse a log written from another input or with another configuration."""
    want = source_identity(spec, source)
    have = state.header.get("source")
    if have != want:
        diff = sorted(k for k in set(want) | set(have or {}) if (have or {}).get(k) != want.get(k))
        raise InputError(f"--resume: {path} was written from another source ({', '.join(diff)} differ: "
                         f"{(have or {}).get('spec')!s:.120} vs {want.get('spec')!s:.120}); refusing to mix them")
    if state.header.get("config_sha256") != config_digest(cfg):
        raise InputError(f"--resume: {path} was written with another pipeline configuration "
                         f"(config_sha256 differs); rerun with the same --config and options")


def apply_resume(sink: Any, state: ResumeState) -> None:
    """Cut the log after its last complete frame, end its open episodes, continue the numbering."""
    if state.cut < state.size:
        sink.truncate_to(state.cut)
    for _ep, e in sorted(state.open_episodes.items()):
        rec = {**e, "event": "episode_ended", "t": round(state.last_t, 6), "frame": state.start - 1,
               "t_end": round(state.last_t, 6), "interrupted": True}
        sink.write_record(rec)
    sink.episode_offset = state.next_episode
