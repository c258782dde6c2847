"""Evaluation plots (matplotlib, PNG): error vs distance, cumulative accuracy, per-band bars."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from deixis._deps import require

__all__ = ["plot_direction_report"]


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
    ax.set_xlabel("hand distance (m)")
    ax.set_ylabel("angular error (deg)")
    ax.set_title(f"error vs distance ({rep.get('method', '')})")
    ax.legend()
    ax.grid(alpha=0.3)
    files["error_vs_distance"] = out / "error_vs_distance.png"
    fig.tight_layout()
    fig.savefig(files["error_vs_distance"], dpi=110)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(6, 4))
    taus = np.linspace(0, 45, 181)
    n = max(rep["count"], 1)
    ax.plot(taus, [(axis <= t).sum() / n for t in taus], label="axis-only")
    ax.plot(taus, [(signed <= t).sum() / n for t in taus], label="sign-aware")
    for t in (10, 15, 20):
        ax.axvline(t, color="grey", lw=0.5, ls="--")
    ax.set_xlabel("threshold tau (deg)")
    ax.set_ylabel("accuracy")
    ax.set_ylim(0, 1)
    ax.set_title("cumulative accuracy")
    ax.legend()
    ax.grid(alpha=0.3)
    files["cumulative_accuracy"] = out / "cumulative_accuracy.png"
    fig.tight_layout()
    fig.savefig(files["cumulative_accuracy"], dpi=110)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(6, 4))
    bands = [b for b, v in rep["per_band"].items() if v["count"]]
    means = [rep["per_band"][b]["mean_axis_error_deg"] or 0 for b in bands]
    accs = [100 * (rep["per_band"][b]["accuracy_axis"] or {}).get("20", 0) for b in bands]
    x = np.arange(len(bands))
    ax.bar(x - 0.2, means, 0.4, label="mean axis error (deg)")
    ax.bar(x + 0.2, accs, 0.4, label="accuracy at 20 deg (%)")
    ax.set_xticks(x, [f"{b}\n(n={rep['per_band'][b]['count']})" for b in bands])
    ax.set_title("per distance band")
    ax.legend()
    files["per_band"] = out / "per_band.png"
    fig.tight_layout()
    fig.savefig(files["per_band"], dpi=110)
    plt.close(fig)
    return files
