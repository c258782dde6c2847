"""Running independent tasks on an engine: ``local`` (a process pool) or ``ray`` (one Ray task
per item on a cluster: ``RAY_ADDRESS`` or ``address=`` connects to an existing one, otherwise a
local one starts). Failed tasks are retried; results come back in the order of the inputs, so
they are identical whichever engine ran them.

Example:
    >>> results = map_tasks(str.upper, ["a", "b"], engine="local")  # doctest: +SKIP
"""

from __future__ import annotations

import logging
import os
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from typing import Any

from deixis._deps import require
from deixis.errors import InputError

__all__ = ["ENGINES", "map_tasks"]

log = logging.getLogger(__name__)

ENGINES = ("local", "ray")


def _safe(fn: Callable[[Any], Any], item: Any, retries: int) -> tuple[Any, str | None]:
    last = None
    for attempt in range(retries + 1):
        try:
            return fn(item), None
        except Exception as exc:  # a task's failure is a result: it is reported, the batch goes on
            last = f"{type(exc).__name__}: {exc}"
            log.warning("task %r failed (attempt %d of %d): %s", item, attempt + 1, retries + 1, last)
    return None, last


def map_tasks(fn: Callable[[Any], Any], items: Sequence[Any], *, engine: str = "local", workers: int | None = None,
              retries: int = 1, address: str | None = None, progress: Callable[[int, int], None] | None = None,
              ) -> list[tuple[Any, str | None]]:
    """Run ``fn`` on every item; returns ``(result, None)`` or ``(None, reason)`` per item, in order.

    Args:
        fn: a picklable top-level function.
        items: its inputs.
        engine: ``local`` or ``ray``.
        workers: processes (local) or CPUs for a local Ray instance; default: all cores.
        retries: extra attempts for a task that raises.
        address: a Ray cluster address (else ``RAY_ADDRESS``, else a local instance).
        progress: called with (done, total) as tasks finish.
    """
    if engine not in ENGINES:
        raise InputError(f"engine must be one of {ENGINES}, got {engine!r}")
    n = len(items)
    out: list[tuple[Any, str | None]] = [(None, "not run")] * n
    if engine == "local":
        with ProcessPoolExecutor(max_workers=workers or os.cpu_count() or 1) as pool:
            futs = {pool.submit(_safe, fn, it, retries): k for k, it in enumerate(items)}
            for done, fut in enumerate(_as_completed(futs), start=1):
                out[futs[fut]] = fut.result()
                if progress:
                    progress(done, n)
        return out
    ray = require("ray", "ray")
    started = False
    if not ray.is_initialized():
        addr = address or os.environ.get("RAY_ADDRESS")
        kw: dict[str, Any] = {"include_dashboard": False, "log_to_driver": False, "ignore_reinit_error": True}
        if addr:
            ray.init(address=addr, **kw)
        else:
            ray.init(num_cpus=workers or os.cpu_count() or 1, **kw)
        started = True
    try:
        remote = ray.remote(max_retries=retries, retry_exceptions=False)(_safe)
        refs = [remote.remote(fn, it, retries) for it in items]
        pending = list(refs)
        done_count = 0
        while pending:
            ready, pending = ray.wait(pending, num_returns=1)
            done_count += len(ready)
            if progress:
                progress(done_count, n)
        for k, ref in enumerate(refs):
            try:
                out[k] = ray.get(ref)
            except Exception as exc:  # a worker that died after its retries
                out[k] = (None, f"{type(exc).__name__}: {exc}")
    finally:
        if started:
            ray.shutdown()
    return out


def _as_completed(futs: dict[Any, int]) -> Any:
    from concurrent.futures import as_completed

    return as_completed(futs)
