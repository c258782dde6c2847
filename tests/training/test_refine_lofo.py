"""Leave-one-family-out folds: no held-out family reaches a fit, fits are shared, and applying
a model to rows gives keypoint_line's answer when the model is absent."""

import numpy as np
import pytest

from deixis.direction import estimate_direction
from deixis.evaluation.runner import summarise_rows
from deixis.training.refine_lofo import FoldFitter, corrected, evaluate_rows, family_cv, run_fold

from ..direction.test_keypoints import INTR, _err, _hand

torch = pytest.importorskip("torch")


def _rows(family, n, seed):
    rng = np.random.default_rng(seed)
    out = []
    for i in range(n):
        d = np.array([rng.uniform(0.4, 1.0), rng.uniform(-0.5, 0.5), rng.uniform(-0.9, -0.2)])
        d /= np.linalg.norm(d)
        pts, uv, mcp, tip = _hand(rng, d)
        est = estimate_direction(pts, method="keypoint_line", pixels_uv=uv, index_mcp_px=mcp,
                                 index_tip_px=tip, intrinsics=INTR)
        assert est.ok
        out.append({"seed": seed, "family": family, "id": i, "info": dict(est.info), "direction": est.direction,
                    "truth": d, "mcp": mcp, "tip": tip, "intrinsics": INTR, "origin": est.origin,
                    "points_used": est.points_used, "n_points": est.n_points, "bound_deg": est.bound_deg,
                    "notes": list(est.notes), "sensor": family[:1], "los": "45-60",
                    "band": "close", "form": "one_finger", "forearm": "0-10", "distance_m": 1.0,
                    "angle_to_los_deg": 50.0})
    return out


@pytest.fixture(scope="module")
def rows():
    return {f: _rows(f, 12, k + 1) for k, f in enumerate(("a1", "b1", "c1"))}


def test_rows_without_a_model_are_keypoint_lines_answer(rows):
    r = rows["a1"][0]
    d, info = corrected(r, None)
    assert np.allclose(d, r["direction"]) and "correction_deg" not in info
    d0, info0 = corrected(r, np.zeros(2))  # a zero correction is keypoint_line's line
    assert _err(d0, r["direction"]) < 1e-6 and info0["correction_deg"] == pytest.approx(0.0, abs=1e-5)
    ev = evaluate_rows(rows["a1"], None, None)
    want = [_err(x["direction"], x["truth"]) for x in rows["a1"]]
    assert np.allclose([e["axis_error_deg"] for e in ev], want, atol=1e-9)
    s = summarise_rows(ev)
    assert s["count"] == 12 and s["reliability"]["count"] == 12


def test_folds_never_fit_on_held_out_families_and_share_fits(rows):
    fitter = FoldFitter([r for f in rows.values() for r in f], epochs=30)
    train = frozenset({"a1", "b1"})
    setting, oof, table, sel = family_cv(fitter, train, [frozenset({"a1"}), frozenset({"b1"})],
                                         grid=[(4, 0.01)])
    assert setting == (4, 0.01) and oof.shape == (24, 2) and int(sel.sum()) == 24
    assert len(table) == 1 and np.isfinite(table[0]["mean_deg"])
    # the inner models saw one training family each, never c1
    assert fitter.fit(frozenset({"b1"}), 4, 0.01).meta["families"] == ["b1"]
    assert fitter.fit(frozenset({"a1"}), 4, 0.01) is fitter.fit(frozenset({"a1"}), 4, 0.01)
    fold = run_fold(fitter, train, [frozenset({"a1"}), frozenset({"b1"})], rows["c1"], grid=[(4, 0.01)])
    assert fold["model"].meta["families"] == ["a1", "b1"] and len(fold["sigma_weights"]) == 11
    one, two = fold["train_coverage"]  # on the out-of-group predictions it was calibrated on
    assert fold["sigma_model"].meta["hidden"] == fold["sigma_setting"] and len(fold["sigma_cv"]) == 4
    assert one == pytest.approx(0.68, abs=0.06) and one <= two <= 1.0
    assert len(fold["rows"]) == 12 and all(r["sigma_deg"] > 0 for r in fold["rows"])
    with pytest.raises(ValueError, match="two inner groups"):
        family_cv(fitter, train, [frozenset({"a1"})])


def test_prefit_in_processes_gives_the_serial_fits(rows):
    keys = [(frozenset({"a1"}), 4, 0.01), (frozenset({"b1", "c1"}), 4, 0.01)]
    serial = FoldFitter([r for f in rows.values() for r in f], epochs=20)
    parallel = FoldFitter([r for f in rows.values() for r in f], epochs=20)
    parallel.prefit(keys, workers=2)
    for k in keys:
        a, b = serial.fit(*k), parallel.fit(*k)
        assert np.allclose(a.w1, b.w1) and np.allclose(a.b2, b.b2) and a.meta == b.meta
