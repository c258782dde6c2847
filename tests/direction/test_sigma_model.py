"""The blended-quantile sigma model: its arithmetic, its file block and its checks."""

import json

import numpy as np
import pytest

from deixis.direction.refine import MODEL_PATH, REFINE_FEATURES, RefineModel, load_model
from deixis.direction.sigma_model import QuantileNet, QuantileSigma
from deixis.errors import InputError


def _model(hidden: int) -> QuantileSigma:
    rng = np.random.default_rng(0)
    f = 3

    def net(b2: float) -> QuantileNet:
        if hidden:
            return QuantileNet(rng.normal(size=(f, hidden)), rng.normal(size=hidden), rng.normal(size=hidden), b2)
        return QuantileNet(np.zeros((f, 0)), np.zeros(0), rng.normal(size=f), b2)
    return QuantileSigma(np.array([1.0, 2.0, 3.0]), np.array([1.0, 2.0, 0.5]), net(1.5), net(2.5),
                         0.3, 0.1, {"hidden": hidden})


@pytest.mark.parametrize("hidden", [0, 4])
def test_log_sigma_is_the_blend_of_the_two_quantiles(hidden):
    m = _model(hidden)
    x = np.array([[1.5, 0.0, 3.2], [0.0, 2.0, 2.0]])
    z = (x - m.mean) / m.scale

    def q(n: QuantileNet) -> np.ndarray:
        h = np.tanh(z @ n.w1 + n.b1) if hidden else z
        return h @ n.w2 + n.b2
    want = 0.1 + 0.3 * q(m.q68) + 0.7 * (q(m.q95) - np.log(2.0))
    assert m.log_sigma(x) == pytest.approx(want)
    assert m.sigma_deg(x) == pytest.approx(np.clip(np.exp(want), 0.5, 90.0))
    back = QuantileSigma.from_json(json.loads(json.dumps(m.to_json())))
    assert back.log_sigma(x) == pytest.approx(m.log_sigma(x))


def test_bad_blocks_are_errors_that_name_the_fields():
    d = _model(4).to_json()
    d["q95"]["w2"] = [1.0]
    with pytest.raises(InputError, match=r"sigma model q95: expected b1 \(4,\) and w2 \(4,\)"):
        QuantileSigma.from_json(d)
    with pytest.raises(InputError, match="expected mean, scale, q68, q95"):
        QuantileSigma.from_json({"mean": [0.0]})


def test_a_model_file_without_a_sigma_block_has_none(tmp_path):
    d = json.loads(MODEL_PATH.read_text())
    d.pop("sigma")
    p = tmp_path / "m.json"
    p.write_text(json.dumps(d))
    assert load_model(p).sigma is None
    assert RefineModel.from_json(d).to_json() == d  # and it writes none back
    shipped = load_model().sigma
    assert shipped is not None and shipped.n_features == 11 + len(REFINE_FEATURES)  # sigma features + refinement inputs
