"""Direction accuracy by factor family on the wide-randomised generator, and on the seed's mix.

Part 1 (the figures that count): each of the six families (three sensors x two person
variants, see ``deixis.synth.variation``) is rendered with ``--count`` frames of the seed's
distance mix (seed ``--seed``, 20261214 by default, used by no test) and cached under
``--cache`` (/tmp). Every method is evaluated on every family with simulated detector
keypoints (3 px Gaussian, 5% outliers of 8-25 px) where it uses them. The tuning family
(``kinect_v1-a``) is the only one any choice was made on; the other five are pooled as
*held out*. ``keypoint_refined``'s learned model was trained on all six families (other
seeds; ``train_direction_refine.py``), so its rows here are on families it has seen; its
held-out figure is that script's leave-one-out table. Printed: the method comparison, the default's error by angle to the line of sight,
distance band, hand form, finger-forearm angle, sensor and family, and the sigma reliability.

Part 2: the seed's configurations on the original generator's seed mix (184 frames), as before.

``--fit-sigma`` fits the sigma model's weights on the tuning family and prints them (they go
into ``deixis.direction.uncertainty.SIGMA_WEIGHTS``; ``keypoint_refined``'s come with its
model). ``--from-json FILE --rerun keypoint_refined`` evaluates only that method again (after
retraining it) and keeps the saved run's other rows. ``--check`` prints the figure of the
small fixed set the staleness test recomputes.

Run: python benchmarks/bench_accuracy.py [--count 184] [--seed S] [--json FILE] [--fit-sigma]
"""

from __future__ import annotations

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # noqa: E402
import json  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

import _common  # noqa: E402
from _common import machine, write_blocks  # noqa: E402
from deixis.direction.uncertainty import fit_sigma_weights  # noqa: E402
from deixis.evaluation import evaluate_isl  # noqa: E402
from deixis.evaluation.factors import FACTOR_TABLES  # noqa: E402
from deixis.evaluation.families import DEFAULT_CACHE, evaluate_families  # noqa: E402
from deixis.synth.dataset import write_synth_dataset  # noqa: E402
from deixis.synth.variation import FAMILIES, TUNING_FAMILIES  # noqa: E402

METHODS = [
    ("keypoint_refined (default)", "keypoint_refined", {}, "noisy"),
    ("keypoint_refined, exact keypoints", "keypoint_refined", {}, "truth"),
    ("keypoint_line", "keypoint_line", {}, "noisy"),
    ("keypoint_line, exact keypoints", "keypoint_line", {}, "truth"),
    ("distal_line", "distal_line", {}, "none"),
    ("pca", "pca", {}, "none"),
    ("plane_sweep", "plane_sweep", {}, "none"),
    ("plane_sweep_ref", "plane_sweep_ref", {}, "none"),
]
SEED_CONFIGS = [
    ("`pca` (baseline: v1 of the whole segment)", "pca", {"score": "nearest"}, "none"),
    ("`plane_sweep`, seed's segmentation score and sign rule", "plane_sweep",
     {"score": "inverse_depth", "sign": "human"}, "none"),
    ("`plane_sweep_ref`, seed's segmentation score and sign rule", "plane_sweep_ref",
     {"score": "inverse_depth", "sign": "human"}, "none"),
    ("`plane_sweep`", "plane_sweep", {"score": "nearest"}, "none"),
    ("`plane_sweep_ref`", "plane_sweep_ref", {"score": "nearest"}, "none"),
    ("`distal_line`", "distal_line", {"score": "nearest"}, "none"),
    ("`keypoint_line`, detector-noise keypoints", "keypoint_line", {"score": "nearest"}, "noisy"),
    ("`keypoint_refined` (default), detector-noise keypoints", "keypoint_refined", {"score": "nearest"}, "noisy"),
]
#: The sigma fit pools the benchmark's seed with these (the tuning family's development set).
FIT_EXTRA_SEEDS = (1,)
#: The staleness test's fixed set: a held-out family, few frames, its own seed.
CHECK = {"family": "realsense_d435-b", "count": 12, "seed": 7}


def _f(x: float | None, unit: str = "°") -> str:
    return "-" if x is None else f"{x:.2f}{unit}"


def _p(x: float | None) -> str:
    return "-" if x is None else f"{100 * x:.1f}%"


def check_figure(cache: Path = DEFAULT_CACHE) -> float:
    rep = evaluate_families([CHECK["family"]], count=CHECK["count"], seed=CHECK["seed"], cache=cache)
    return float(rep["families"][CHECK["family"]]["mean_axis_error_deg"])


def fit_sigma(args: argparse.Namespace) -> None:
    print(f"fitting sigma weights on the tuning families {TUNING_FAMILIES} only\n")
    out = {}
    methods = args.fit_methods.split(",") if args.fit_methods else \
        ["keypoint_line", "distal_line", "pca", "plane_sweep", "plane_sweep_ref"]
    if "keypoint_refined" in methods:
        raise SystemExit("keypoint_refined's sigma weights are fitted with its model, inside the "
                         "training families: benchmarks/train_direction_refine.py")
    for method in methods:
        seeds = (args.seed, *FIT_EXTRA_SEEDS)
        print(f"{method}: seeds {seeds} pooled")
        rows = []
        for seed in seeds:
            rep = evaluate_families(list(TUNING_FAMILIES), count=args.count, seed=seed, method=method,
                                    keypoints="noisy" if method.startswith("keypoint") else "none",
                                    cache=args.cache)
            rows += [r for r in rep["tuning_rows"] if r.get("estimate_features") is not None]
        if method.startswith("keypoint"):
            rows = [r for r in rows if r["estimate_features"][8] == 0.0]  # with keypoints
        x = np.array([r["estimate_features"] for r in rows])
        e = np.array([r["axis_error_deg"] for r in rows])
        out[method] = fit_sigma_weights(x, e, coverage_2sigma=0.95)
    print("SIGMA_WEIGHTS = {")
    for k, w in out.items():
        print(f'    "{k}": ({", ".join(f"{v:.4f}" for v in w)}),')
    print("}")


README = Path(__file__).resolve().parents[1] / "README.md"
BLOCKS = ("methods", "factors", "reliability", "check", "seed-mix")


def replace_block(text: str, name: str, body: str) -> str:
    """``text`` with its ``<!-- bench_accuracy NAME -->`` block replaced by ``body``."""
    return _common.replace_block(text, "bench_accuracy", name, body)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--count", type=int, default=184, help="frames per family (seed's mix)")
    ap.add_argument("--seed", type=int, default=20261214)
    ap.add_argument("--cache", type=Path, default=DEFAULT_CACHE)
    ap.add_argument("--json", type=Path, default=None)
    ap.add_argument("--fit-sigma", action="store_true")
    ap.add_argument("--fit-methods", default="", help="with --fit-sigma: only these methods (comma-separated)")
    ap.add_argument("--check", action="store_true", help="only the staleness test's fixed-set figure")
    ap.add_argument("--skip-seed-mix", action="store_true")
    ap.add_argument("--skip-families", action="store_true", help="only part 2 (the seed's mix)")
    ap.add_argument("--write-readme", action="store_true",
                    help="replace the <!-- bench_accuracy ... --> blocks of README.md")
    ap.add_argument("--from-json", type=Path, default=None,
                    help="the tables of a saved run (--json FILE) instead of a new run")
    ap.add_argument("--rerun", default="",
                    help="with --from-json: evaluate again only the rows of these methods (comma-"
                         "separated, e.g. keypoint_refined after retraining it); the rest is the saved run's")
    args = ap.parse_args()
    print(f"machine: {machine()}")
    if args.fit_sigma:
        fit_sigma(args)
        return
    if args.check:
        print(check_line(check_figure(args.cache)))
        return
    t0 = time.perf_counter()
    if args.from_json is not None:
        saved = json.loads(args.from_json.read_text())
        results, check, seed_mix = saved["results"], saved.get("check_deg"), saved.get("seed_mix")
        if args.rerun:
            results, check, seed_mix = rerun(args, results, seed_mix)
            args.from_json = None  # a new run: time it, save it
    else:
        results, check, seed_mix = {}, None, None
        if not args.skip_families:
            results = {name: evaluate_families(None, count=args.count, seed=args.seed, method=method,
                                               method_params=params, keypoints=kp, cache=args.cache)
                       for name, method, params, kp in METHODS}
            check = check_figure(args.cache)
        if not args.skip_seed_mix:
            seed_mix = part2(args)
    blocks = part1_blocks(results, args, check) if results else {}
    if seed_mix:
        blocks["seed-mix"] = seed_mix
    for name in BLOCKS:
        if name in blocks:
            print(f"\n{blocks[name]}")
    if results and args.from_json is None:
        print(f"\n(took {time.perf_counter() - t0:.0f} s)")
    if args.json and args.from_json is None:
        slim = {k: {kk: vv for kk, vv in v.items() if not kk.endswith("rows")} for k, v in results.items()}
        args.json.write_text(json.dumps({"seed": args.seed, "count": args.count, "results": slim,
                                         "check_deg": check, "seed_mix": seed_mix}, indent=1, default=str))
        print(f"\nwrote {args.json}")
    if args.write_readme:
        write_blocks(README, "bench_accuracy", blocks)


def rerun(args: argparse.Namespace, results: dict, seed_mix: str | None) -> tuple[dict, float, str | None]:
    """The saved run with the rows of the ``--rerun`` methods evaluated again (part 1, the
    check figure and, unless skipped, their rows of part 2)."""
    again = set(args.rerun.split(","))
    for name, method, params, kp in METHODS:
        if method in again:
            results[name] = evaluate_families(None, count=args.count, seed=args.seed, method=method,
                                              method_params=params, keypoints=kp, cache=args.cache)
    if seed_mix and not args.skip_seed_mix:
        seed_mix = part2(args, [c for c in SEED_CONFIGS if c[1] in again], seed_mix)
    return results, check_figure(args.cache), seed_mix


def check_line(figure: float | None) -> str:
    return (f"fixed check set ({CHECK['count']} frames of {CHECK['family']}, seed {CHECK['seed']}): "
            f"default mean axis error **{figure:.2f}°**.")


def part1_blocks(results: dict, args: argparse.Namespace, check: float | None) -> dict[str, str]:
    """The README blocks of part 1 from the evaluated methods (``evaluate_families`` reports)."""
    first = next(iter(results.values()))
    lines = [f"Families: {', '.join(FAMILIES)}; tuning: {', '.join(TUNING_FAMILIES)}; the rest held out "
             f"({args.count} frames per family, seed {args.seed}; held out = the "
             f"{len(first['held_out'])} families pooled). **`keypoint_refined`'s model was trained on "
             "all six families** (other seeds): its rows here are on families it has seen; its "
             "generalisation figure is the leave-one-out table above.", "",
             "| method | tuning family: mean | **held out: mean axis err** | median | ≤20° | near camera (15-30°) | "
             "close | far | distant | within 1σ / 2σ |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for name, _, _, _ in METHODS:
        rep = results[name]
        p, t, nc, rel = rep["pooled"], rep["tuning"], rep["near_camera"], rep["pooled"]["reliability"]
        pb = p["per_band"]
        tok = name.split(" ")[0].rstrip(",")
        label = f"`{tok}`{name[len(tok):]}"
        label = f"**{label}**" if name == METHODS[0][0] else label

        def bold(x: str, first: bool = name == METHODS[0][0]) -> str:
            return f"**{x}**" if first else x
        lines.append(
            f"| {label} | {_f(t['mean_axis_error_deg'])} | {bold(_f(p['mean_axis_error_deg']))} | "
            f"{_f(p['median_axis_error_deg'])} | {_p(p['accuracy_axis']['20'])} | "
            f"{_f(nc['mean_axis_error_deg'])} ({_p(nc['within_20'])} ≤20°) | "
            f"{_f(pb['close']['mean_axis_error_deg'])} | {_f(pb['far']['mean_axis_error_deg'])} | "
            f"{_f(pb['distant']['mean_axis_error_deg'])} | {_p(rel['within_1sigma'])} / {_p(rel['within_2sigma'])} |")
    default = results[METHODS[0][0]]
    pooled = default["pooled"]
    labels = {"los": "angle to line of sight", "band": "distance band", "form": "hand form",
              "forearm": "finger-forearm angle", "sensor": "sensor", "family": "family (held out)"}
    fac: list[str] = []
    for key in FACTOR_TABLES:
        table = pooled["by_factor"].get(key)
        if not table:
            continue
        fac += ["", f"| {labels[key]} | samples | mean axis err | median | ≤20° |", "|---|---|---|---|---|"]
        fac += [f"| {value} | {v['count']} | {_f(v['mean_axis_error_deg'])} | "
                f"{_f(v['median_axis_error_deg'])} | {_p(v['within_20'])} |" for value, v in table.items()]
    rl = ["| families | samples | within 1σ | within 2σ | median σ | flagged uncertain | "
          "mean err trusted / uncertain |", "|---|---|---|---|---|---|---|"]
    rels = [("tuning (" + ", ".join(f"`{f}`" for f in default["tuning_families"]) + ", benchmark seed)",
             default["tuning"]["reliability"])]
    rels += [(f"`{f}`", default["families"][f]["reliability"]) for f in default["held_out"]]
    rels.append(("**all held out**", pooled["reliability"]))
    for name, r in rels:
        rl.append(f"| {name} | {r['count']} | {_p(r['within_1sigma'])} | {_p(r['within_2sigma'])} | "
                  f"{_f(r.get('median_sigma_deg'))} | {_p(r.get('uncertain'))} | "
                  f"{_f(r.get('mean_error_trusted_deg'))} / {_f(r.get('mean_error_uncertain_deg'))} |")
    rl += ["", "By sigma quartile (held out): " + "; ".join(
        f"σ≈{q['median_sigma_deg']:.1f}°: mean err {q['mean_error_deg']:.1f}°, "
        f"{100 * q['within_1sigma']:.0f}% within 1σ" for q in pooled["reliability"]["by_sigma_quartile"]) + "."]
    out = {"methods": "\n".join(lines), "factors": "\n".join(fac[1:]), "reliability": "\n".join(rl)}
    if check is not None:
        out["check"] = check_line(check)
    return out


def part2(args: argparse.Namespace, configs: list | None = None, saved: str | None = None) -> str:
    """Part 2's table; with ``saved`` (a previous table) only the rows of ``configs`` are new."""
    out = Path(tempfile.mkdtemp(prefix="deixis-acc-"))
    write_synth_dataset(out, seed=args.seed, overwrite=True)
    lines = ["| configuration | mean axis err | ≤10° | ≤15° | ≤20° | mean signed err | signed ≤20° | "
             "close | far | distant |", "|---|---|---|---|---|---|---|---|---|---|"]
    old = {ln.split(" | ")[0][2:]: ln for ln in (saved or "").splitlines() if ln.startswith("| ")}
    names = {c[0] for c in (configs if configs is not None else SEED_CONFIGS)}
    for name, method, params, kp in SEED_CONFIGS:
        if saved is not None and name not in names and name in old:
            lines.append(old[name])
            continue
        rep = evaluate_isl(out, method=method, method_params=params, keypoints=kp)
        a, pb = rep["accuracy_axis"], rep["per_band"]
        lines.append(
            f"| {name} | {_f(rep['mean_axis_error_deg'])} | {_p(a['10'])} | {_p(a['15'])} | {_p(a['20'])} | "
            f"{_f(rep['mean_error_deg'])} | {_p(rep['accuracy']['20'])} | "
            f"{pb['close']['mean_axis_error_deg']:.1f}° | {pb['far']['mean_axis_error_deg']:.1f}° | "
            f"{pb['distant']['mean_axis_error_deg']:.1f}° |")
    return "\n".join(lines)


if __name__ == "__main__":
    main()
