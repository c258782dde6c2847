"""Train ``keypoint_refined`` on all six families; estimate its generalisation leave-one-out.

Rows: ``keypoint_line`` on the frames of training seeds (1-3 by default: never the
benchmark's seed 20261214 nor the check set's seed 7) of every family of
``deixis.synth.variation``, two simulated detector-keypoint draws per frame; and the
benchmark's rows (seed 20261214, the keypoints ``bench_accuracy.py`` draws). Rows are cached
per family and seed under ``--rows`` (/tmp).

1. **Leave one family out** (6 folds) and **leave one sensor out** (3 folds: train on the four
   families of the other two sensors). Inside each fold's training families only: the setting
   (hidden units, weight decay) is chosen by cross-validation leaving one training family out
   (one training sensor out in the sensor folds), the
   sigma model is fitted on that setting's out-of-fold corrections, and the model is refitted on
   every training row. The held-out families' benchmark rows judge it; the folds are pooled.
2. **The shipped model**: the same procedure on all six families (the setting by
   leave-one-family-out CV, the sigma weights from its out-of-fold corrections), written to
   ``deixis/direction/refine_model.json``; its sigma weights are printed for
   ``deixis.direction.uncertainty.SIGMA_WEIGHTS``.

The figure of the shipped model's generalisation is the leave-one-out estimate of part 1, not
its score on families it has seen.

Run: nice -n 10 python benchmarks/train_direction_refine.py [--write-readme] [--from-json F]
     [--bench-seed S --skip-ship --json F]  (the folds judged on other frames: a check on captures no choice read)
"""

from __future__ import annotations

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse  # noqa: E402
import dataclasses  # noqa: E402
import json  # noqa: E402
import pickle  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402
from typing import Any  # noqa: E402

from _common import machine  # noqa: E402
from deixis.direction.refine import MODEL_PATH  # noqa: E402
from deixis.evaluation.families import near_camera  # noqa: E402
from deixis.evaluation.runner import summarise_rows  # noqa: E402
from deixis.synth.variation import FAMILIES  # noqa: E402
from deixis.training.direction_refine import collect_rows  # noqa: E402
from deixis.training.refine_lofo import GRID, FoldFitter, evaluate_rows, run_fold  # noqa: E402

BENCH_SEED = 20261214
README = Path(__file__).resolve().parents[1] / "README.md"
BLOCKS = ("lofo", "lofo-factors")


def load_rows(family: str, seed: int, folder: Path, bench: bool = False) -> list[dict[str, Any]]:
    p = folder / f"{family}-{seed}{'-bench' if bench else ''}.pkl"
    if p.exists():
        rows: list[dict[str, Any]] = pickle.loads(p.read_bytes())
        return rows
    rows = collect_rows(family, [seed], draws=1 if bench else 2, benchmark=bench)
    p.write_bytes(pickle.dumps(rows))
    return rows


def _f(x: float | None) -> str:
    return "-" if x is None else f"{x:.2f}°"


def _p(x: float | None) -> str:
    return "-" if x is None else f"{100 * x:.1f}%"


def summary_line(name: str, rows: list[dict[str, Any]], extra: str = "") -> str:
    s, nc = summarise_rows(rows), near_camera(rows)
    rel, pb = s["reliability"], s["per_band"]
    return (f"| {name} | {s['count']} | {_f(s['mean_axis_error_deg'])} | {_f(s['median_axis_error_deg'])} | "
            f"{_p(s['accuracy_axis']['20'])} | {_f(nc['mean_axis_error_deg'])} | "
            f"{_f(pb['close']['mean_axis_error_deg'])} / {_f(pb['far']['mean_axis_error_deg'])} / "
            f"{_f(pb['distant']['mean_axis_error_deg'])} | {_p(rel['within_1sigma'])} / "
            f"{_p(rel['within_2sigma'])} | {_p(rel.get('uncertain'))} | {extra} |")


def with_failures(rows: list[dict[str, Any]], seed: int = BENCH_SEED) -> list[dict[str, Any]]:
    """``rows`` plus a failed row for each benchmark frame of their families that has none (where
    ``keypoint_line``, and so ``keypoint_refined``, gave no direction): as ``bench_accuracy``
    counts them, in the count and as misses, not in the mean."""
    from deixis.evaluation.families import family_dataset
    from deixis.io.isl import list_isl_ids, read_isl_sample
    from deixis.training.direction_refine import sample_factors

    out = list(rows)
    for fam in dict.fromkeys(r["family"] for r in rows):
        folder = family_dataset(fam, 184, seed)
        seen = {r["id"] for r in rows if r["family"] == fam}
        for i in list_isl_ids(folder):
            if i not in seen:
                s = read_isl_sample(folder, i)
                out.append({"id": i, "direction": None, "truth": s.direction.tolist(), "error_deg": None,
                            "axis_error_deg": None, "time_ms": None, "bound_deg": None, "status": "failed",
                            "reason": "no direction", **sample_factors(s, fam)})
    return out


def tables(res: dict[str, Any]) -> dict[str, str]:
    head = ["| held out (folds pooled) | samples | **mean axis err** | median | ≤20° | near camera (15-30°) | "
            "close / far / distant | within 1σ / 2σ | flagged uncertain | setting chosen inside the fold |",
            "|---|---|---|---|---|---|---|---|---|---|"]
    seed = int(res.get("bench_seed", BENCH_SEED))
    for fold in (*res["lofo"].values(), *res["loso"].values()):
        fold["rows"] = with_failures(fold["rows"], seed)
    res["baseline_rows"] = with_failures(res["baseline_rows"], seed)
    lofo = [r for f in res["lofo"].values() for r in f["rows"]]
    loso = [r for f in res["loso"].values() for r in f["rows"]]
    lines = [f"Training seeds {res['seeds']} of every family, two keypoint draws per frame; held-out "
             f"rows: the benchmark's seed {seed} (184 frames per family). "
             f"Settings searched: {', '.join(f'{h} hidden / {w}' for h, w in res['grid'])}.", "", *head,
             summary_line("`keypoint_line` (no learning), all six families", res["baseline_rows"]),
             summary_line("**leave one family out** (6 folds)", lofo),
             summary_line("**leave one sensor out** (3 folds)", loso)]

    def setting(f: dict[str, Any]) -> str:
        sig = f.get("sigma_setting")
        return f"{f['setting'][0]} / {f['setting'][1]}" + ("" if sig is None else
                                                          f"; sigma {'linear' if sig == 0 else f'{sig} hidden'}")
    lines += [summary_line(f"family `{k}` (trained on the other five)", f["rows"], setting(f))
              for k, f in res["lofo"].items()]
    lines += [summary_line(f"sensor `{k}` (trained on the other two sensors)", f["rows"], setting(f))
              for k, f in res["loso"].items()]
    def train_cov(f: dict[str, Any]) -> tuple[float, float]:
        # the blend's calibration rows: the chosen width's out-of-group quantile predictions
        t = next((t for t in f.get("sigma_cv", []) if t["hidden"] == f.get("sigma_setting")), None)
        return (t["within_1sigma"], t["within_2sigma"]) if t else tuple(f["train_coverage"])
    cov = [train_cov(f) for f in (*res["lofo"].values(), *res["loso"].values())]
    lines += ["", "Sigma on the folds' own training rows (out-of-fold corrections, and for the learned sigma "
              "its out-of-group quantile predictions, where it was calibrated): "
              f"{100 * min(c[0] for c in cov):.1f}-{100 * max(c[0] for c in cov):.1f}% within 1σ, "
              f"{100 * min(c[1] for c in cov):.1f}-{100 * max(c[1] for c in cov):.1f}% within 2σ"
              + (f"; the shipped model {100 * train_cov(res['shipped'])[0]:.1f}% / "
                 f"{100 * train_cov(res['shipped'])[1]:.1f}%" if "shipped" in res else "") + "."]
    for name, rows in (("leave one family out", lofo), ("leave one sensor out", loso)):
        rel = summarise_rows(rows)["reliability"]
        lines += ["", f"Sigma, {name}: mean error of trusted / `uncertain` estimates "
                  f"{_f(rel.get('mean_error_trusted_deg'))} / {_f(rel.get('mean_error_uncertain_deg'))}; by sigma "
                  "quartile: " + "; ".join(f"σ≈{q['median_sigma_deg']:.1f}°: mean err {q['mean_error_deg']:.1f}°, "
                                           f"{100 * q['within_1sigma']:.0f}% within 1σ" for q in rel["by_sigma_quartile"]) + "."]
    labels = {"los": "angle to line of sight", "band": "distance band", "form": "hand form",
              "forearm": "finger-forearm angle", "sensor": "sensor", "family": "family"}
    sl, sx = summarise_rows(lofo)["by_factor"], summarise_rows(loso)["by_factor"]
    fac: list[str] = []
    for key, label in labels.items():
        fac += ["", f"| {label} | samples | leave one family out: mean | ≤20° | leave one sensor out: mean | ≤20° |",
                "|---|---|---|---|---|---|"]
        fac += [f"| {v} | {t['count']} | {_f(t['mean_axis_error_deg'])} | {_p(t['within_20'])} | "
                f"{_f(sx[key][v]['mean_axis_error_deg'])} | {_p(sx[key][v]['within_20'])} |"
                for v, t in sl[key].items()]
    return {"lofo": "\n".join(lines), "lofo-factors": "\n".join(fac[1:])}


def _fold(fitter: FoldFitter, train: set[str], inner: list[set[str]], test: list[dict[str, Any]]) -> dict[str, Any]:
    t0 = time.perf_counter()
    out = run_fold(fitter, frozenset(train), [frozenset(g) for g in inner], test, grid=GRID)
    print(f"  setting {out['setting']}, inner CV " + ", ".join(
        f"{t['hidden']}/{t['weight_decay']}: {t['mean_deg']:.2f}°" for t in out["cv"]) +
        "; sigma CV " + ", ".join(f"{t['hidden']}: {t['coverage_deviation']:.3f}" for t in out["sigma_cv"]) +
        f" ({time.perf_counter() - t0:.0f} s)", flush=True)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", default="1-3", help="training seeds of every family, e.g. 1-3")
    ap.add_argument("--epochs", type=int, default=800)
    ap.add_argument("--workers", type=int, default=2, help="processes for the fits")
    ap.add_argument("--rows", type=Path, default=Path("/tmp/dir2-rows"), help="row cache folder")
    ap.add_argument("--out", type=Path, default=MODEL_PATH)
    ap.add_argument("--json", type=Path, default=Path("/tmp/dir2-lofo.json"), help="results (for --from-json)")
    ap.add_argument("--from-json", type=Path, default=None, help="print/write the tables of a saved run")
    ap.add_argument("--skip-ship", action="store_true", help="do not train and write the shipped model")
    ap.add_argument("--bench-seed", type=int, default=BENCH_SEED,
                    help="seed of the held-out frames (another seed: a check on captures no choice read)")
    ap.add_argument("--write-readme", action="store_true")
    args = ap.parse_args()
    print(f"machine: {machine()}")
    if args.from_json is not None:
        res = json.loads(args.from_json.read_text())
    else:
        res = run_all(args)
    blocks = tables(res)
    for b in BLOCKS:
        print(f"\n{blocks[b]}")
    if args.write_readme:
        from _common import write_blocks

        write_blocks(README, "bench_accuracy", blocks)


def run_all(args: argparse.Namespace) -> dict[str, Any]:
    lo, _, hi = args.seeds.partition("-")
    seeds = list(range(int(lo), int(hi or lo) + 1))
    args.rows.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    train = {f: [r for s in seeds for r in load_rows(f, s, args.rows)] for f in FAMILIES}
    bench = {f: load_rows(f, args.bench_seed, args.rows, bench=True) for f in FAMILIES}
    print(f"rows: {sum(map(len, train.values()))} training, {sum(map(len, bench.values()))} benchmark "
          f"({time.perf_counter() - t0:.0f} s)", flush=True)
    res: dict[str, Any] = {"seeds": seeds, "bench_seed": args.bench_seed, "grid": list(GRID), "lofo": {}, "loso": {},
                           "baseline_rows": evaluate_rows([r for f in FAMILIES for r in bench[f]], None, None)}
    fitter = FoldFitter([r for f in FAMILIES for r in train[f]], epochs=args.epochs)
    everything = frozenset(FAMILIES)
    sensor_sets = [frozenset(f for f, v in FAMILIES.items() if v.sensor == s) for s in {v.sensor for v in FAMILIES.values()}]
    # every training set the folds' inner CV and fold models use, fitted ahead in parallel
    sets = {everything - {a} for a in FAMILIES} | {everything - {a, b} for a in FAMILIES for b in FAMILIES if a != b}
    sets |= {everything - s - t for s in sensor_sets for t in sensor_sets if s != t}
    t1 = time.perf_counter()
    fitter.prefit([(fs, h, w) for fs in sorted(sets, key=sorted) for h, w in GRID], workers=args.workers)
    print(f"{len(sets) * len(GRID)} fits ({time.perf_counter() - t1:.0f} s)", flush=True)
    slim = ("setting", "cv", "sigma_weights", "sigma_setting", "sigma_cv", "train_coverage",
            "loglinear_train_coverage", "rows")
    sensors = {s: {f for f, v in FAMILIES.items() if v.sensor == s} for s in sorted({v.sensor for v in FAMILIES.values()})}
    for fam in FAMILIES:
        print(f"leave out family {fam}", flush=True)
        rest = set(FAMILIES) - {fam}
        out = _fold(fitter, rest, [{f} for f in sorted(rest)], bench[fam])
        res["lofo"][fam] = {k: out[k] for k in slim}
    for sensor, held in sensors.items():
        print(f"leave out sensor {sensor} ({', '.join(sorted(held))})", flush=True)
        rest = set(FAMILIES) - held
        # inside the fold, the setting is chosen leaving one of the two training sensors out
        out = _fold(fitter, rest, [g for s, g in sensors.items() if s != sensor],
                    [r for f in sorted(held) for r in bench[f]])
        res["loso"][sensor] = {k: out[k] for k in slim}
    if not args.skip_ship:
        print("shipped model: all six families", flush=True)
        out = _fold(fitter, set(FAMILIES), [{f} for f in FAMILIES], [])
        model = out["model"]
        model.meta.update({"draws": 2, "setting_by": "leave-one-family-out CV",
                           "sigma_weights": [round(w, 4) for w in out["sigma_weights"]]})
        model = dataclasses.replace(model, sigma=out["sigma_model"])
        args.out.write_text(json.dumps(model.to_json(), separators=(",", ":")) + "\n")
        print(f"wrote {args.out} ({args.out.stat().st_size} bytes); sigma weights for SIGMA_WEIGHTS"
              f"['keypoint_refined']: ({', '.join(f'{w:.4f}' for w in out['sigma_weights'])})")
        res["shipped"] = {k: out[k] for k in ("setting", "cv", "sigma_weights", "sigma_setting", "sigma_cv",
                                              "train_coverage", "loglinear_train_coverage")}
    args.json.write_text(json.dumps(res, default=str))
    print(f"wrote {args.json} ({time.perf_counter() - t0:.0f} s in all)")
    return res


if __name__ == "__main__":
    main()
