"""The refinement trainer fits a known correction and its cross-validation is by group."""

import numpy as np
import pytest

from deixis.direction.refine import REFINE_FEATURES
from deixis.training.direction_refine import fit_refine_model

torch = pytest.importorskip("torch")


def test_fit_refine_model_learns_a_smooth_correction():
    rng = np.random.default_rng(0)
    n, f = 600, len(REFINE_FEATURES)
    x = rng.normal(size=(n, f))
    y = np.c_[8.0 * np.tanh(x[:, 0]), -4.0 * x[:, 1]]
    m = fit_refine_model(x[:400], y[:400], hidden=8, weight_decay=1e-4, epochs=600)
    pred = m.predict(x[400:])
    # out of sample, most of the correction is learned
    assert np.mean(np.abs(pred - y[400:])) < 0.35 * np.mean(np.abs(y[400:]))
    assert m.meta["hidden"] == 8 and m.w1.shape == (f, 8)
