"""Direction accuracy by factor family on the wide-randomised generator, and on the seed's mix.

Part 1 (the figures that count): each of the six families (three sensors x two person
variants, see ``deixis.synth.variation``) is rendered with ``--count`` frames of the seed's
distance mix (seed ``--seed``, 20261214 by default, used by no test) and cached under
``--cache`` (/tmp). Every method is evaluated on every family with simulated detector
keypoints (3 px Gaussian, 5% outliers of 8-25 px) where it uses them. The tuning family
(``kinect_v1-a``) is the only one any choice was made on; the other five are pooled as
*held out*. Printed: the method comparison, the default's error by angle to the line of sight,
distance band, hand form, finger-forearm angle, sensor and family, and the sigma reliability.

Part 2: the seed's configurations on the original generator's seed mix (184 frames), as before.

``--fit-sigma`` fits the sigma model's weights on the tuning family and prints them (they go
into ``deixis.direction.uncertainty.SIGMA_WEIGHTS``). ``--check`` prints the figure of the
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

from _common import machine  # noqa: E402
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
    ("keypoint_line without keypoints (= distal_line)", "keypoint_line", {}, "none"),
    ("distal_line", "distal_line", {}, "none"),
    ("pca", "pca", {}, "none"),
    ("plane_sweep", "plane_sweep", {}, "none"),
    ("plane_sweep_ref", "plane_sweep_ref", {}, "none"),
]
SEED_CONFIGS = [
    ("pca (baseline)", "pca", {"score": "nearest"}, "none"),
    ("plane_sweep, seed's segmentation and sign", "plane_sweep", {"score": "inverse_depth", "sign": "human"}, "none"),
    ("plane_sweep_ref, seed's segmentation and sign", "plane_sweep_ref", {"score": "inverse_depth", "sign": "human"},
     "none"),
    ("plane_sweep", "plane_sweep", {"score": "nearest"}, "none"),
    ("plane_sweep_ref", "plane_sweep_ref", {"score": "nearest"}, "none"),
    ("distal_line", "distal_line", {"score": "nearest"}, "none"),
    ("keypoint_line, simulated keypoints", "keypoint_line", {"score": "nearest"}, "noisy"),
    ("keypoint_refined (default), simulated keypoints", "keypoint_refined", {"score": "nearest"}, "noisy"),
]
#: The sigma fit pools the benchmark's seed with these (the tuning family's development set).
FIT_EXTRA_SEEDS = (1,)
#: ... and for ``keypoint_refined`` with these, which its model was not trained on (it was
#: trained on seeds 1-10: see benchmarks/train_direction_refine.py).
FIT_EXTRA_SEEDS_REFINED = (11, 12)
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
        ["keypoint_refined", "keypoint_line", "distal_line", "pca", "plane_sweep", "plane_sweep_ref"]
    for method in methods:
        seeds = (args.seed, *(FIT_EXTRA_SEEDS_REFINED if method == "keypoint_refined" else FIT_EXTRA_SEEDS))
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
    args = ap.parse_args()
    print(f"machine: {machine()}")
    if args.fit_sigma:
        fit_sigma(args)
        return
    if args.check:
        print(f"fixed check set ({CHECK['count']} frames of {CHECK['family']}, seed {CHECK['seed']}): "
              f"default mean axis error {check_figure(args.cache):.2f}°")
        return
    t0 = time.perf_counter()
    results: dict[str, dict] = {}
    if not args.skip_families:
        part1(args, results, t0)
    if not args.skip_seed_mix:
        part2(args)
    if args.json:
        slim = {k: {kk: vv for kk, vv in v.items() if not kk.endswith("rows")} for k, v in results.items()}
        args.json.write_text(json.dumps({"seed": args.seed, "count": args.count, "results": slim},
                                        indent=1, default=str))
        print(f"\nwrote {args.json}")


def part1(args: argparse.Namespace, results: dict, t0: float) -> None:
    print(f"families: {', '.join(FAMILIES)}; tuning: {', '.join(TUNING_FAMILIES)}; the rest held out")
    print(f"{args.count} frames per family (seed {args.seed}), cached in {args.cache}\n")
    print("| method | tuning: mean | held out: mean axis err | median | ≤20° | near camera (15-30°) | "
          "close | far | distant | 1σ / 2σ |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for name, method, params, kp in METHODS:
        rep = evaluate_families(None, count=args.count, seed=args.seed, method=method, method_params=params,
                                keypoints=kp, cache=args.cache)
        results[name] = rep
        p, t, nc, rel = rep["pooled"], rep["tuning"], rep["near_camera"], rep["pooled"]["reliability"]
        pb = p["per_band"]
        print(f"| {name} | {_f(t['mean_axis_error_deg'])} | {_f(p['mean_axis_error_deg'])} | "
              f"{_f(p['median_axis_error_deg'])} | {_p(p['accuracy_axis']['20'])} | "
              f"{_f(nc['mean_axis_error_deg'])} ({_p(nc['within_20'])} ≤20°) | "
              f"{_f(pb['close']['mean_axis_error_deg'])} | {_f(pb['far']['mean_axis_error_deg'])} | "
              f"{_f(pb['distant']['mean_axis_error_deg'])} | {_p(rel['within_1sigma'])} / {_p(rel['within_2sigma'])} |",
              flush=True)
    default = results[METHODS[0][0]]
    pooled = default["pooled"]
    labels = {"los": "angle to line of sight", "band": "distance band", "form": "hand form",
              "forearm": "finger-forearm angle", "sensor": "sensor", "family": "family (held out)"}
    for key in FACTOR_TABLES:
        table = pooled["by_factor"].get(key)
        if not table:
            continue
        print(f"\ndefault on the held-out families, by {labels[key]}:\n")
        print(f"| {labels[key]} | samples | mean axis err | median | ≤20° |")
        print("|---|---|---|---|---|")
        for value, v in table.items():
            print(f"| {value} | {v['count']} | {_f(v['mean_axis_error_deg'])} | "
                  f"{_f(v['median_axis_error_deg'])} | {_p(v['within_20'])} |")
    print("\nsigma reliability of the default (errors within 1 and 2 predicted sigmas):\n")
    print("| families | samples | within 1σ | within 2σ | median σ | uncertain | mean err trusted / uncertain |")
    print("|---|---|---|---|---|---|---|")
    rels = [("tuning (" + ", ".join(default["tuning_families"]) + ")", default["tuning"]["reliability"])]
    rels += [(f, default["families"][f]["reliability"]) for f in default["held_out"]]
    rels.append(("all held out", pooled["reliability"]))
    for name, r in rels:
        print(f"| {name} | {r['count']} | {_p(r['within_1sigma'])} | {_p(r['within_2sigma'])} | "
              f"{_f(r.get('median_sigma_deg'))} | {_p(r.get('uncertain'))} | "
              f"{_f(r.get('mean_error_trusted_deg'))} / {_f(r.get('mean_error_uncertain_deg'))} |")
    print("\nby sigma quartile (held out): " + "; ".join(
        f"σ≈{q['median_sigma_deg']:.1f}°: mean err {q['mean_error_deg']:.1f}°, {100 * q['within_1sigma']:.0f}% within 1σ"
        for q in pooled["reliability"]["by_sigma_quartile"]))
    print(f"\nfixed check set ({CHECK['count']} frames of {CHECK['family']}, seed {CHECK['seed']}): "
          f"default mean axis error {check_figure(args.cache):.2f}°")
    print(f"(part 1 took {time.perf_counter() - t0:.0f} s)")


def part2(args: argparse.Namespace) -> None:
    out = Path(tempfile.mkdtemp(prefix="deixis-acc-"))
    write_synth_dataset(out, seed=args.seed, overwrite=True)
    print(f"\nthe original generator's seed mix (184 frames, seed {args.seed}):\n")
    print("| configuration | mean axis err | ≤10° | ≤15° | ≤20° | mean signed err | signed ≤20° | close | far | distant |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for name, method, params, kp in SEED_CONFIGS:
        rep = evaluate_isl(out, method=method, method_params=params, keypoints=kp)
        a, pb = rep["accuracy_axis"], rep["per_band"]
        print(f"| {name} | {_f(rep['mean_axis_error_deg'])} | {_p(a['10'])} | {_p(a['15'])} | {_p(a['20'])} | "
              f"{_f(rep['mean_error_deg'])} | {_p(rep['accuracy']['20'])} | "
              f"{pb['close']['mean_axis_error_deg']:.1f}° | {pb['far']['mean_axis_error_deg']:.1f}° | "
              f"{pb['distant']['mean_axis_error_deg']:.1f}° |", flush=True)


if __name__ == "__main__":
    main()
