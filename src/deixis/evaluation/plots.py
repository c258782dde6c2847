"""Evaluation plots (matplotlib, PNG): error vs distance, cumulative accuracy, per-band bars."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from deixis._deps import require

__all__ = ["plot_direction_report"]


def _labelled(ax: Any, xlabel: str, ylabel: str, title: str) -> None:
    """Axis labels, title, legend and a light grid of a line or scatter panel."""
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.legend()
    ax.grid(alpha=0.3)


def _save(plt: Any, fig: Any, path: Path) -> Path:
    """Write ``fig`` as a PNG at ``path`` and free it."""
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_direction_report(rep: dict[str, Any], out_dir: str | Path) -> dict[str, Path]:
    """Write three PNGs for a direction report; returns their paths by name."""
    mpl = require("matplotlib", "plots")
    mpl.use("Agg")
    plt = require("matplotlib.pyplot", "plots")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    ok = [s for s in rep["samples"] if s["status"] == "ok"]
    dist = np.array([s.get("distance_m") or np.nan for s in ok])
    axis = np.array([s["axis_error_deg"] for s in ok])
    signed = np.array([s["error_deg"] for s in ok])
    files: dict[str, Path] = {}

    fig, ax = plt.subplots(figsize=(6, 4))
    ax.scatter(dist, axis, s=12, alpha=0.7, label="axis-only")
    ax.scatter(dist, signed, s=8, alpha=0.4, marker="x", label="sign-aware")
    _labelled(ax, "hand distance (m)", "angular error (deg)", f"error vs distance ({rep.get('method', '')})")
    files["error_vs_distance"] = _save(plt, fig, out / "error_vs_distance.png")

    fig, ax = plt.subplots(figsize=(6, 4))
    taus = np.linspace(0, 45, 181)
    n = max(rep["count"], 1)
    ax.plot(taus, [(axis <= t).sum() / n for t in taus], label="axis-only")
    ax.plot(taus, [(signed <= t).sum() / n for t in taus], label="sign-aware")
    for t in (10, 15, 20):
        ax.axvline(t, color="grey", lw=0.5, ls="--")
    ax.set_ylim(0, 1)
    _labelled(ax, "threshold tau (deg)", "accuracy", "cumulative accuracy")
    files["cumulative_accuracy"] = _save(plt, fig, out / "cumulative_accuracy.png")

    bands = [b for b, v in rep["per_band"].items() if v["count"]]
    means = [rep["per_band"][b]["mean_axis_error_deg"] or 0 for b in bands]
    accs = [100 * (rep["per_band"][b]["accuracy_axis"] or {}).get("20", 0) for b in bands]
    x = np.arange(len(bands))
    labels = [f"{b}\n(n={rep['per_band'][b]['count']})" for b in bands]
    # two panels: degrees and percent never share an axis
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(8, 3.6))
    ax1.bar(x, means, 0.6, color="#4c72b0")
    ax1.set_xticks(x, labels)
    ax1.set_ylabel("mean axis error (deg)")
    ax1.set_title("mean axis error")
    ax2.bar(x, accs, 0.6, color="#55a868")
    ax2.set_xticks(x, labels)
    ax2.set_ylabel("samples within 20 deg (%)")
    ax2.set_ylim(0, 100)
    ax2.set_title("accuracy at 20 deg")
    fig.suptitle("per distance band")
    files["per_band"] = _save(plt, fig, out / "per_band.png")
    return files
