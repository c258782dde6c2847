"""Running independent tasks on an engine: ``local`` (a process pool) or ``ray`` (one Ray task
per item on a cluster: ``RAY_ADDRESS`` or ``address=`` connects to an existing one, otherwise a
local one starts). Failed tasks are retried (but not bad input: an :class:`InputError` fails at once);
results come back in the order of the inputs, so they are identical whichever engine ran them.

The local pool survives a worker that dies (SIGKILL, the OOM killer): the tasks it lost are
retried in a fresh pool, up to ``retries`` times, and then reported as failed; the tasks that
finished keep their results. SIGTERM to the main process is forwarded to the workers, the
remaining tasks are reported as interrupted and the results so far are returned.

Example:
    >>> results = map_tasks(str.upper, ["a", "b"], engine="local")  # doctest: +SKIP
"""

from __future__ import annotations

import logging
import os
import signal
import threading
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from typing import Any

from deixis._deps import require
from deixis.errors import InputError

__all__ = ["ENGINES", "BatchTerminated", "map_tasks"]

log = logging.getLogger(__name__)

ENGINES = ("local", "ray")


def _label(item: Any) -> str:
    """A short name of a task for messages (its first element, not a whole config dict)."""
    head = item[0] if isinstance(item, tuple) and item else item
    return str(head)[:120]


def _safe(fn: Callable[[Any], Any], item: Any, retries: int) -> tuple[Any, str | None]:
    last = None
    for attempt in range(retries + 1):
        try:
            return fn(item), None
        except InputError as exc:  # bad input fails the same way every time: not retried
            return None, f"bad input: {exc}"
        except Exception as exc:  # a task's failure is a result: it is reported, the batch goes on
            last = f"{type(exc).__name__}: {exc}"
            log.warning("task %s failed (attempt %d of %d): %s", _label(item), attempt + 1, retries + 1, last)
    return None, last


def _worker_init() -> None:
    # workers die on SIGTERM (forwarded by the main process) instead of running its handler
    signal.signal(signal.SIGTERM, signal.SIG_DFL)


class _Terminated:
    """SIGTERM during a local batch: remember it and pass it on to the pool's workers."""

    def __init__(self) -> None:
        self.flag = False
        self.pool: ProcessPoolExecutor | None = None
        self._old: Any = None

    def __enter__(self) -> _Terminated:
        if threading.current_thread() is threading.main_thread():
            self._old = signal.signal(signal.SIGTERM, self._handle)
        return self

    def _handle(self, signum: int, _frame: Any) -> None:
        self.flag = True
        procs = getattr(self.pool, "_processes", None) or {}
        for proc in list(procs.values()):
            try:
                proc.terminate()
            except Exception:  # noqa: S110 - a worker that is already gone
                pass

    def __exit__(self, *exc: object) -> None:
        if self._old is not None:
            signal.signal(signal.SIGTERM, self._old)


def _map_local(fn: Callable[[Any], Any], items: Sequence[Any], workers: int, retries: int,
               progress: Callable[[int, int], None] | None) -> tuple[list[tuple[Any, str | None]], bool]:
    n = len(items)
    out: list[tuple[Any, str | None]] = [(None, "not run")] * n
    pending, deaths, done = list(range(n)), [0] * n, 0
    with _Terminated() as term:
        while pending and not term.flag:
            lost: list[int] = []
            pool = ProcessPoolExecutor(max_workers=max(1, min(workers, len(pending))), initializer=_worker_init)
            term.pool = pool
            try:
                futs = {pool.submit(_safe, fn, items[k], retries): k for k in pending}
                for fut in as_completed(futs):
                    k = futs[fut]
                    try:
                        out[k] = fut.result()
                    except BrokenProcessPool:
                        lost.append(k)
                        continue
                    done += 1
                    if progress:
                        progress(done, n)
            finally:
                pool.shutdown(wait=True, cancel_futures=True)
                term.pool = None
            pending = []
            for k in sorted(lost):
                deaths[k] += 1
                if term.flag:
                    out[k] = (None, "interrupted (SIGTERM) before it finished")
                elif deaths[k] > retries:
                    out[k] = (None, f"its worker process died {deaths[k]} time(s) (killed, or out of memory?)")
                else:
                    pending.append(k)
            if pending:
                log.warning("a worker process died; retrying %d lost task(s) in a fresh pool: %s",
                            len(pending), ", ".join(_label(items[k]) for k in pending[:5]))
    return out, term.flag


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
    if workers is not None and workers < 1:
        raise InputError(f"workers must be >= 1, got {workers}")
    if retries < 0:
        raise InputError(f"retries must be >= 0, got {retries}")
    out: list[tuple[Any, str | None]] = [(None, "not run")] * n
    if engine == "local":
        out, terminated = _map_local(fn, items, workers or os.cpu_count() or 1, retries, progress)
        if terminated:
            raise BatchTerminated(out)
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


class BatchTerminated(Exception):  # noqa: N818 - a signal, not an error
    """SIGTERM arrived during a local batch; ``results`` holds what finished (in order)."""

    def __init__(self, results: list[tuple[Any, str | None]]) -> None:
        super().__init__("terminated by SIGTERM")
        self.results = results
