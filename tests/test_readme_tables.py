"""README tables come from the benchmark scripts: the E1 table is recomputed and compared."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _load(name: str):
    """A benchmark script as a module (its folder on the path: the scripts import _common)."""
    import sys

    if str(ROOT / "benchmarks") not in sys.path:
        sys.path.insert(0, str(ROOT / "benchmarks"))
    spec = importlib.util.spec_from_file_location(name, ROOT / "benchmarks" / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _bench():
    return _load("bench_experiments")


def test_the_e1_table_is_a_marked_block():
    bench = _bench()
    block = bench.readme_block((ROOT / "README.md").read_text())
    assert block.startswith("| E1 (600 trials) |") and "`fused`" in block


@pytest.mark.slow
def test_the_e1_table_is_not_stale():
    """Fails when the code changed the figures and the README was not regenerated with
    ``python benchmarks/bench_experiments.py --write-readme``."""
    bench = _bench()
    assert bench.readme_block((ROOT / "README.md").read_text()) == bench.compute()


def _accuracy_bench():
    return _load("bench_accuracy")


def _assert_blocks(text: str, names) -> None:
    for name in names:
        assert f"<!-- bench_accuracy {name} -->" in text and f"<!-- /bench_accuracy {name} -->" in text


def test_the_accuracy_tables_are_marked_blocks():
    """Every table ``bench_accuracy.py --write-readme`` writes has its block, and the default's
    row leads the method table."""
    bench = _accuracy_bench()
    text = (ROOT / "README.md").read_text()
    _assert_blocks(text, bench.BLOCKS)
    methods = text.split("<!-- bench_accuracy methods -->")[1].split("<!-- /bench_accuracy methods -->")[0]
    rows = [r for r in methods.splitlines() if r.startswith("| ") and not r.startswith("| method")]
    assert rows[0].startswith("| **`keypoint_refined` (default)**")
    assert bench.replace_block(text, "check", "x").count("<!-- bench_accuracy check -->\nx\n<!-- /bench") == 1


def test_the_leave_one_out_tables_are_marked_blocks():
    """``train_direction_refine.py --write-readme`` writes the default's generalisation figure:
    leave one family out and leave one sensor out, pooled, lead its table."""
    mod = _load("train_direction_refine")
    text = (ROOT / "README.md").read_text()
    _assert_blocks(text, mod.BLOCKS)
    lofo = text.split("<!-- bench_accuracy lofo -->")[1].split("<!-- /bench_accuracy lofo -->")[0]
    rows = [r for r in lofo.splitlines() if r.startswith("| ") and not r.startswith("| held out")]
    assert rows[1].startswith("| **leave one family out** (6 folds) | 1104 |")
    assert rows[2].startswith("| **leave one sensor out** (3 folds) | 1104 |")


def test_the_hand_direction_speed_table_is_the_default_methods_block():
    """``bench_hand_direction.py --write-readme`` writes the default method's timing block, one
    row per hand distance it measures."""
    from deixis.direction import DEFAULT_METHOD

    mod = _load("bench_hand_direction")
    text = (ROOT / "README.md").read_text()
    block = text.split(f"<!-- bench_hand_direction {DEFAULT_METHOD} -->")[1].split(
        f"<!-- /bench_hand_direction {DEFAULT_METHOD} -->")[0]
    rows = [r for r in block.splitlines() if r.startswith("| ") and r[2].isdigit()]
    assert [float(r.split()[1]) for r in rows] == list(mod.DISTANCES_M)
