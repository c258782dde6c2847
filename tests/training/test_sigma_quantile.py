"""Fitting the blended-quantile sigma: coverage on new rows whose error scale steps with a feature
(which a log-linear sigma cannot follow)."""

import numpy as np
import pytest

pytest.importorskip("torch")

from deixis.direction.uncertainty import fit_sigma_weights  # noqa: E402
from deixis.training.sigma_quantile import calibrate_blend, fit_quantile_sigma  # noqa: E402


def _rows(n: int, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    x = rng.uniform(0, 1, size=(n, 2))
    scale = np.where(np.abs(x[:, 0] - 0.5) > 0.3, 20.0, 3.0) * (1.0 + x[:, 1])
    return x, scale * np.abs(rng.normal(0, 1, n)), rng.integers(0, 2, n)


def test_sigma_covers_68_and_95_percent_of_new_rows_where_log_linear_cannot():
    x, err, groups = _rows(2000, 0)
    model, table = fit_quantile_sigma(x, err, groups, grid=(8,), epochs=600)
    assert [t["hidden"] for t in table] == [8] and model.meta["hidden"] == 8
    assert table[0]["within_1sigma"] == pytest.approx(0.68, abs=0.005)  # calibrated out of group
    xt, et, _ = _rows(4000, 1)
    s = model.sigma_deg(xt)
    assert np.mean(et <= s) == pytest.approx(0.68, abs=0.03)
    assert np.mean(et <= 2 * s) > 0.90
    # the log-linear sigma, spread for 95% within 2 sigma, falls far short on the same rows
    w = np.array(fit_sigma_weights(np.c_[np.ones(len(x)), x], err, coverage_2sigma=0.95))
    s_lin = np.exp(np.c_[np.ones(len(xt)), xt] @ w)
    assert np.mean(et <= 2 * s_lin) < np.mean(et <= 2 * s) - 0.08
    # the sigma follows the step of the error's scale
    edge = np.abs(xt[:, 0] - 0.5) > 0.35
    assert np.median(s[edge]) > 3 * np.median(s[np.abs(xt[:, 0] - 0.5) < 0.25])


def test_calibrate_blend_hits_68_percent_within_one_sigma():
    rng = np.random.default_rng(3)
    y = np.log(np.abs(rng.standard_cauchy(2000)) + 0.1)
    q68, q95 = rng.normal(0.2, 0.3, 2000), rng.normal(1.5, 0.3, 2000)
    blend, shift = calibrate_blend(q68, q95, y)
    ls = shift + blend * q68 + (1 - blend) * (q95 - np.log(2.0))
    assert np.mean(y <= ls) == pytest.approx(0.68, abs=0.002)


def test_one_group_is_an_error():
    x, err, _ = _rows(50, 0)
    with pytest.raises(ValueError, match="two groups or more"):
        fit_quantile_sigma(x, err, np.zeros(50))
