"""Thesis-style tables (4-2, 5-1, 5-4, 6-1) and plots for experiment results."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from deixis._deps import require

__all__ = ["format_experiment", "plot_experiment"]


def _ms(d: dict[str, Any], key: str = "mean", sd: str = "sd") -> str:
    return f"{d[key]:.3f} ± {d[sd]:.3f}"


def format_experiment(res: dict[str, Any], focus: str = "shoulder_wrist") -> str:
    """Summary over ray models, then the thesis' tables for ``focus`` (its chosen model)."""
    lines = [f"experiment {res['experiment']}: {res['iterations']} iterations, seed {res['seed']}", ""]
    lines.append(f"{'ray model':<18}{'F1':>7}{'prec':>7}{'rec':>7}{'F1 cal':>8}{'dev raw m':>11}"
                 f"{'dev cal m':>11}{'reduction':>11}{'failed':>8}")
    for m, r in res["ray_models"].items():
        raw, cal = r["deviation_m"]["raw"], r["deviation_m"]["calibrated"]
        red = 100 * (1 - cal["mean"] / raw["mean"]) if raw["mean"] else float("nan")
        lines.append(f"{m:<18}{r['f1_mean']:>7.3f}{r['precision_mean']:>7.3f}{r['recall_mean']:>7.3f}"
                     f"{r['calibrated']['f1_mean']:>8.3f}{raw['mean']:>11.3f}{cal['mean']:>11.3f}"
                     f"{red:>10.1f}%{r['failed']:>8}")
    r = res["ray_models"].get(focus) or next(iter(res["ray_models"].values()))
    lines.append("")
    if res["experiment"] == "e1":
        lines.append(f"Table 4-2 ({focus}): F1 score and deviation from target [m] (mean ± SD)")
        lines.append(f"{'panel':<7}{'F1 raw':>8}{'deviation raw':>18}{'F1 cal':>8}{'deviation cal':>18}")
        for tid in res["targets"]:
            dr = r["per_target_deviation"]["raw"].get(tid)
            dc = r["per_target_deviation"]["calibrated"].get(tid)
            lines.append(f"{tid:<7}{r['per_target'][tid]['f1']:>8.3f}{(_ms(dr) if dr else '-'):>18}"
                         f"{r['calibrated']['per_target'][tid]['f1']:>8.3f}{(_ms(dc) if dc else '-'):>18}")
        for kind, a in r.get("anova", {}).items():
            for k, v in a.items():
                if v.get("p") is not None:
                    lines.append(f"ANOVA {kind} deviation by {k}: "
                                 + ", ".join(f"{g} {m:.3f} m" for g, m in v["means"].items())
                                 + f"; F = {v['F']:.2f}, p = {v['p']:.3g}")
    else:
        lines.append(f"Table 5-1 ({focus}): recognition accuracy (mean ± SD over panels)")
        lines.append(f"  F1 {r['f1_mean']:.3f} ± {r['f1_sd']:.3f}   precision {r['precision_mean']:.3f} ± "
                     f"{r['precision_sd']:.3f}   recall {r['recall_mean']:.3f} ± {r['recall_sd']:.3f}   (raw)")
        lines.append(f"  F1 {r['calibrated']['f1_mean']:.3f}   precision {r['calibrated']['precision_mean']:.3f}   "
                     f"recall {r['calibrated']['recall_mean']:.3f}   (calibrated)")
        lines.append("")
        lines.append(f"F1 by observation position ({focus}; raw / calibrated):")
        for c, v in r.get("f1_by_condition", {}).items():
            lines.append(f"  {c:<10} {v['raw']:.3f} / {v['calibrated']:.3f}   deviation "
                         f"{r['deviation_by_condition']['raw'].get(c, float('nan')):.3f} / "
                         f"{r['deviation_by_condition']['calibrated'].get(c, float('nan')):.3f} m")
        lines.append("")
        lines.append(f"Table 5-4 / 6-1 ({focus}): deviation from target [m] (mean ± SD)")
        lines.append(f"{'':<26}{'no calibration':>20}{'with calibration':>20}")
        raw, cal = r["deviation_m"]["raw"], r["deviation_m"]["calibrated"]
        for label, k, s in (("deviation from target", "mean", "sd"), ("horizontal component", "horizontal_mean", "horizontal_sd"),
                            ("vertical component", "vertical_mean", "vertical_sd")):
            lines.append(f"{label:<26}{_ms(raw, k, s):>20}{_ms(cal, k, s):>20}")
        for kind, a in r.get("anova", {}).items():
            for group, tests in a.items():
                for cond, v in tests.items():
                    if v.get("p") is not None:
                        lines.append(f"ANOVA {kind} deviation {group.replace('_', ' ')} {cond}: "
                                     + ", ".join(f"{g} {m:.3f} m" for g, m in v["means"].items())
                                     + f"; p = {v['p']:.3g}")
    return "\n".join(lines)


def plot_experiment(res: dict[str, Any], out_dir: str | Path, focus: str = "shoulder_wrist") -> dict[str, Path]:
    """Confusion matrix, hit points over the panel layout, deviation by condition (PNG)."""
    from deixis.experiments.simulate import e1_layout, e2_layout

    mpl = require("matplotlib", "plots")
    mpl.use("Agg")
    plt = require("matplotlib.pyplot", "plots")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    r = res["ray_models"].get(focus) or next(iter(res["ray_models"].values()))
    layout = e1_layout() if res["experiment"] == "e1" else e2_layout()
    files: dict[str, Path] = {}
    cm = np.array(r["confusion"]["matrix"], float)
    labels = r["confusion"]["labels"]
    fig, ax = plt.subplots(figsize=(6, 5))
    ax.imshow(cm / np.maximum(cm.sum(axis=1, keepdims=True), 1), cmap="Blues", vmin=0, vmax=1)
    ax.set_xticks(range(len(labels)), labels, rotation=90)
    ax.set_yticks(range(cm.shape[0]), labels[: cm.shape[0]])
    ax.set_xlabel("predicted")
    ax.set_ylabel("true")
    ax.set_title(f"{res['experiment']} confusion ({focus}, raw)")
    files["confusion"] = out / "confusion.png"
    fig.tight_layout()
    fig.savefig(files["confusion"], dpi=110)
    plt.close(fig)
    planes = sorted({p for t in layout.targets if (p := layout.scene.target(t).plane) is not None})
    fig, axes = plt.subplots(1, len(planes), figsize=(6 * len(planes), 4.5), squeeze=False)
    for ax, pname in zip(axes[0], planes, strict=True):
        plane = layout.scene.plane(pname)
        for tid in layout.targets:
            t = layout.scene.target(tid)
            if t.plane != pname or t.size is None:
                continue
            c = plane.to_plane_coords(t.center)
            w, h = t.size
            ax.add_patch(mpl.patches.Rectangle((c[0] - w / 2, c[1] - h / 2), w, h, fill=False, color="tab:blue"))
            ax.text(c[0], c[1], tid, ha="center", va="center", color="tab:blue")
        pts = np.array([plane.to_plane_coords(np.array(row["hit"])) for row in r["rows"]
                        if "hit" in row and row["plane"] == pname])
        if len(pts):
            ax.scatter(pts[:, 0], pts[:, 1], s=4, color="tab:red", alpha=0.4, label="estimated hits (raw)")
        cal = np.array([plane.to_plane_coords(np.array(row["hit_calibrated"])) for row in r["rows"]
                        if "hit_calibrated" in row and row["plane"] == pname])
        if len(cal):
            ax.scatter(cal[:, 0], cal[:, 1], s=4, color="tab:green", alpha=0.4, label="calibrated hits")
        ax.set_aspect("equal")
        ax.set_title(f"{pname}: hit points over the panels")
        ax.legend(loc="upper right", fontsize=7)
    files["hits"] = out / "hits.png"
    fig.tight_layout()
    fig.savefig(files["hits"], dpi=110)
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(7, 4))
    models = list(res["ray_models"])
    raw = [res["ray_models"][m]["deviation_m"]["raw"]["mean"] for m in models]
    cal_m = [res["ray_models"][m]["deviation_m"]["calibrated"]["mean"] for m in models]
    x = np.arange(len(models))
    ax.bar(x - 0.2, raw, 0.4, label="no calibration")
    ax.bar(x + 0.2, cal_m, 0.4, label="with calibration")
    ax.set_xticks(x, models, rotation=30)
    ax.set_ylabel("deviation from target (m)")
    ax.legend()
    files["deviation_by_model"] = out / "deviation_by_model.png"
    fig.tight_layout()
    fig.savefig(files["deviation_by_model"], dpi=110)
    plt.close(fig)
    if len(res["conditions"]) > 1:
        fig, ax = plt.subplots(figsize=(7, 4))
        conds = list(res["conditions"])
        vals = [r["deviation_by_condition"]["raw"].get(c, np.nan) for c in conds]
        valc = [r["deviation_by_condition"]["calibrated"].get(c, np.nan) for c in conds]
        x = np.arange(len(conds))
        ax.bar(x - 0.2, vals, 0.4, label="no calibration")
        ax.bar(x + 0.2, valc, 0.4, label="with calibration")
        ax.set_xticks(x, conds, rotation=45)
        ax.set_ylabel("deviation (m)")
        ax.set_title(f"deviation by observation position ({focus})")
        ax.legend()
        files["deviation_by_condition"] = out / "deviation_by_condition.png"
        fig.tight_layout()
        fig.savefig(files["deviation_by_condition"], dpi=110)
        plt.close(fig)
    return files
