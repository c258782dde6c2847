"""Helpers shared by the benchmark scripts: timing and a note on the machine."""

from __future__ import annotations

import os
import platform
import statistics
import time
from collections.abc import Callable
from pathlib import Path


def machine() -> str:
    """A one-line description of the machine the figures come from."""
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return f"{cpu}, {os.cpu_count()} cores, Python {platform.python_version()}, {platform.system()}"


def median_ms(fn: Callable[[], object], repeat: int = 7, number: int = 20,
              clock: Callable[[], float] = time.perf_counter) -> tuple[float, list[float]]:
    """Median over ``repeat`` runs of the mean time of ``number`` calls, in ms (and all runs).

    ``clock=time.process_time`` measures the process's own CPU time, which other jobs sharing
    the machine inflate less than wall time."""
    fn()
    runs = []
    for _ in range(repeat):
        t0 = clock()
        for _ in range(number):
            fn()
        runs.append((clock() - t0) / number * 1e3)
    return statistics.median(runs), runs


def replace_block(text: str, tag: str, name: str, body: str) -> str:
    """``text`` with the lines between ``<!-- TAG NAME -->`` and ``<!-- /TAG NAME -->`` replaced
    by ``body``."""
    start, end = f"<!-- {tag} {name} -->", f"<!-- /{tag} {name} -->"
    i, j = text.find(start), text.find(end)
    if i < 0 or j < i:
        raise SystemExit(f"README.md has no {start} ... {end} block")
    return text[: i + len(start)] + "\n" + body.rstrip("\n") + "\n" + text[j:]


def write_blocks(readme: Path, tag: str, blocks: dict[str, str]) -> None:
    """Replace every ``<!-- TAG NAME -->`` block of ``readme`` by ``blocks[NAME]``, and say so."""
    text = readme.read_text()
    for name, body in blocks.items():
        text = replace_block(text, tag, name, body)
    readme.write_text(text)
    print(f"{readme.name}: replaced {', '.join(blocks)}")
