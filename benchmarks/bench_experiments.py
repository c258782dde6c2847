"""The README's E1 table, computed: ``deixis experiment e1`` (seed 0, the thesis' 15 iterations).

Prints the table in the README's Markdown; ``--write-readme`` replaces the block between the
``<!-- bench_experiments e1 -->`` markers in README.md, so the figures there always come from a
run of this script (``tests/test_readme_tables.py`` recomputes them and fails when they are stale).

Run: python benchmarks/bench_experiments.py [--write-readme]
"""

from __future__ import annotations

import argparse
import re
import time
from pathlib import Path
from typing import Any

START, END = "<!-- bench_experiments e1 -->", "<!-- /bench_experiments e1 -->"
README = Path(__file__).resolve().parents[1] / "README.md"


def e1_table(res: dict[str, Any]) -> str:
    """The README's E1 table from ``run_experiment("e1")``'s result."""
    rows = ["| E1 (600 trials) | F1 | F1 calibrated | deviation raw (m) | deviation calibrated (m) | reduction |",
            "|---|---|---|---|---|---|"]
    best = max(res["ray_models"], key=lambda m: res["ray_models"][m]["f1_mean"])
    for m, r in res["ray_models"].items():
        raw, cal = r["deviation_m"]["raw"]["mean"], r["deviation_m"]["calibrated"]["mean"]
        red = 100 * (1 - cal / raw) if raw else float("nan")
        name = f"`{m}`" + (f" ({r['failed']} of {r['trials']} failed)" if r.get("failed") else "")
        cells = [f"{r['f1_mean']:.3f}", f"{r['calibrated']['f1_mean']:.3f}", f"{raw:.3f}", f"{cal:.3f}"]
        if m == best:
            cells = [f"**{c}**" for c in cells]
        rows.append(f"| {name} | " + " | ".join(cells) + f" | {red:.1f}% |")
    return "\n".join(rows)


def compute() -> str:
    from deixis.experiments.run import run_experiment

    return e1_table(run_experiment("e1", seed=0))


def readme_block(text: str) -> str:
    m = re.search(re.escape(START) + r"\n(.*?)\n" + re.escape(END), text, re.S)
    if m is None:
        raise SystemExit(f"README.md has no {START} ... {END} block")
    return m.group(1)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--write-readme", action="store_true", help="replace the E1 table in README.md")
    ap.add_argument("--from-json", type=Path, default=None,
                    help="the table of a saved run (deixis experiment e1 --json FILE) instead of a new run")
    args = ap.parse_args()
    from _common import machine

    t0 = time.perf_counter()
    if args.from_json is not None:
        import json

        table = e1_table(json.loads(args.from_json.read_text()))
    else:
        table = compute()
    print(f"machine: {machine()}; {time.perf_counter() - t0:.0f} s")
    print(table)
    if args.write_readme:
        text = README.read_text()
        old = readme_block(text)
        README.write_text(text.replace(old, table))
        print("README.md updated" if old != table else "README.md already up to date")


if __name__ == "__main__":
    main()
