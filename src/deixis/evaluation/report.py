"""Text tables of evaluation reports, laid out like the seed's Tables V-VII."""

from __future__ import annotations

from typing import Any

from deixis.evaluation.metrics import THRESHOLDS_DEG

__all__ = ["format_direction_report", "format_sweep"]


def _f(x: float | None, fmt: str = "{:.2f}") -> str:
    return "-" if x is None else fmt.format(x)


def _pct(x: float | None) -> str:
    return "-" if x is None else f"{100 * x:.1f}%"


def format_direction_report(rep: dict[str, Any]) -> str:
    """Table VI(a) and (b) for a report from :func:`deixis.evaluation.evaluate_isl`.

    Two rows per threshold kind: *axis* (the seed's metric, a reversed direction counts as
    correct) and *signed* (the direction must point the right way).
    """
    lines = [f"method: {rep.get('method', '?')}  samples: {rep['count']}  failed: {rep['failed']}", ""]
    head = "tau".ljust(22) + "".join(f"{t:>10}°" for t in THRESHOLDS_DEG)
    lines.append(head)
    for kind, within, acc in (("axis", "mean_axis_error_within_deg", "accuracy_axis"),
                              ("signed", "mean_error_within_deg", "accuracy")):
        lines.append(f"mean error ({kind})".ljust(22)
                     + "".join(f"{_f(rep[within][str(t)]):>10}°" for t in THRESHOLDS_DEG))
        lines.append(f"accuracy ({kind})".ljust(22)
                     + "".join(f"{_pct(rep[acc][str(t)]):>11}" for t in THRESHOLDS_DEG))
    lines.append("")
    lines.append(f"overall mean error: axis {_f(rep['mean_axis_error_deg'])}°, signed "
                 f"{_f(rep['mean_error_deg'])}°")
    lines.append("")
    lines.append(f"{'band':<10}{'count':>7}{'mean axis err':>15}{'acc@20 axis':>13}{'acc@20 signed':>15}")
    for band, v in rep["per_band"].items():
        if not v["count"]:
            continue
        lines.append(f"{band:<10}{v['count']:>7}{_f(v['mean_axis_error_deg']):>14}°"
                     f"{_pct((v['accuracy_axis'] or {}).get('20')):>13}{_pct((v['accuracy'] or {}).get('20')):>15}")
    if rep.get("per_form"):
        lines.append("")
        lines.append(f"{'form':<12}{'count':>7}{'mean axis err':>15}{'acc@20 axis':>13}")
        for form, v in rep["per_form"].items():
            lines.append(f"{form:<12}{v['count']:>7}{_f(v['mean_axis_error_deg']):>14}°"
                         f"{_pct((v['accuracy_axis'] or {}).get('20')):>13}")
    labels = {"los": "angle to line of sight", "forearm": "finger-forearm angle", "sensor": "sensor",
              "family": "family"}
    for key, label in labels.items():
        table = rep.get("by_factor", {}).get(key)
        if not table or set(table) == {"unknown"}:
            continue
        lines.append("")
        lines.append(f"{label:<24}{'count':>7}{'mean axis err':>15}{'median':>9}{'acc@20 axis':>13}")
        for value, v in table.items():
            lines.append(f"{value:<24}{v['count']:>7}{_f(v['mean_axis_error_deg']):>14}°"
                         f"{_f(v['median_axis_error_deg']):>8}°{_pct(v['within_20']):>13}")
    rel = rep.get("reliability") or {}
    if rel.get("count"):
        lines.append("")
        lines.append(f"sigma: {_pct(rel['within_1sigma'])} of errors within 1 sigma, "
                     f"{_pct(rel['within_2sigma'])} within 2 (median sigma {_f(rel['median_sigma_deg'])}°); "
                     f"uncertain: {_pct(rel['uncertain'])}")
    t = rep.get("timing_ms", {})
    lines.append("")
    lines.append(f"time per sample: median {_f(t.get('median'), '{:.2f}')} ms, p90 {_f(t.get('p90'), '{:.2f}')} ms")
    if rep["failed"]:
        lines.append("")
        lines.append("failed samples:")
        for sid, reason in list(rep.get("failures", {}).items())[:20]:
            lines.append(f"  {sid}: {reason}")
    return "\n".join(lines)


def format_sweep(rows: list[dict[str, Any]]) -> str:
    """Table VII: (N2, eps2), (N3, eps3), mean axis error, accuracy at 20 deg."""
    lines = [f"{'(N2, eps2)':<12}{'(N3, eps3)':<12}{'mean axis err':>14}{'acc@20 axis':>13}{'signed err':>12}"]
    for r in rows:
        lines.append(f"({r['n2']}, {r['eps2']})".ljust(12) + f"({r['n3']}, {r['eps3']})".ljust(12)
                     + f"{_f(r['mean_axis_error_deg']):>13}°{_pct(r['accuracy_axis_20']):>13}"
                     f"{_f(r['mean_error_deg']):>11}°")
    return "\n".join(lines)
