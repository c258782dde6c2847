"""The torch MLP trainer: it learns, it is deterministic, it leaves torch's settings alone, and
its weights run in numpy without torch."""

import numpy as np
import pytest

from deixis.errors import InputError
from deixis.perception.gesture import MLP

torch = pytest.importorskip("torch", reason="the train extra (torch) is not installed")

from deixis.training.mlp import train_mlp  # noqa: E402


def _blobs(n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Two classes of 2D points: inside (1) or outside (0) the unit circle, plus a noise column."""
    rng = np.random.default_rng(seed)
    x = rng.uniform(-2, 2, (n, 3))
    return x, (np.linalg.norm(x[:, :2], axis=1) < 1.2).astype(float)


def test_learns_a_nonlinear_boundary_and_exports_numpy_weights():
    x, y = _blobs(1500, 0)
    xv, yv = _blobs(400, 1)
    mlp, history = train_mlp(x, y, xv, yv, hidden=32, epochs=150, lr=1e-2, patience=20, seed=0)
    assert isinstance(mlp, MLP) and mlp.w1.shape == (3, 32) and mlp.w2.shape == (32, 2)
    assert all(isinstance(getattr(mlp, k), np.ndarray) for k in ("mean", "std", "w1", "b1", "w2", "b2"))
    acc = float(((mlp.proba(xv)[:, 1] >= 0.5) == (yv == 1)).mean())
    assert acc > 0.95  # a circle: no linear model gets near this (the classes are 28% / 72%)
    assert history[0]["val_loss"] > min(h["val_loss"] for h in history)
    assert 1 <= len(history) <= 150
    # the JSON round trip is what ships: plain numbers
    again = MLP.from_json(mlp.to_json())
    assert np.allclose(again.proba(xv), mlp.proba(xv), atol=1e-4)


def test_same_seed_same_weights_and_torch_settings_restored():
    x, y = _blobs(400, 2)
    xv, yv = _blobs(100, 3)
    threads, det = torch.get_num_threads(), torch.are_deterministic_algorithms_enabled()
    a, ha = train_mlp(x, y, xv, yv, hidden=8, epochs=10, seed=7)
    b, hb = train_mlp(x, y, xv, yv, hidden=8, epochs=10, seed=7)
    c, _ = train_mlp(x, y, xv, yv, hidden=8, epochs=10, seed=8)
    assert np.array_equal(a.w1, b.w1) and np.array_equal(a.w2, b.w2) and ha == hb
    assert not np.array_equal(a.w1, c.w1)
    assert torch.get_num_threads() == threads
    assert torch.are_deterministic_algorithms_enabled() == det


def test_weights_and_soft_targets():
    x, y = _blobs(400, 4)
    soft = np.where(y == 1, 0.5, 0.0)  # "inside" trained towards 0.5: it stays unclear
    mlp, _ = train_mlp(x, soft, x, soft, hidden=16, epochs=60, lr=1e-2, seed=0)
    p_in = mlp.proba(x[y == 1])[:, 1]
    assert 0.35 < float(np.median(p_in)) < 0.65
    weighted, _ = train_mlp(x, y, x, y, w_tr=np.where(y == 1, 10.0, 0.0), hidden=8, epochs=30, seed=0)
    assert float((weighted.proba(x)[:, 1] >= 0.5).mean()) > 0.9  # only the positives counted


def test_bad_inputs_name_what_was_expected():
    x, y = _blobs(20, 5)
    with pytest.raises(InputError, match=r"training set: expected features \(N, D\)"):
        train_mlp(x[:, 0], y, x, y)
    with pytest.raises(InputError, match="targets in 0..1"):
        train_mlp(x, y * 2, x, y)
    with pytest.raises(InputError, match="validation features have 2 columns, training 3"):
        train_mlp(x, y, x[:, :2], y)
    with pytest.raises(InputError, match="weights must be"):
        train_mlp(x, y, x, y, w_tr=np.zeros(20))


def test_without_torch_training_says_how_to_install_and_classifying_still_works(monkeypatch):
    import subprocess
    import sys

    from deixis.errors import MissingDependencyError

    x, y = _blobs(20, 6)
    monkeypatch.setitem(sys.modules, "torch", None)  # what an environment without torch sees
    with pytest.raises(MissingDependencyError, match=r"pip install 'deixis\[train\]'"):
        train_mlp(x, y, x, y)
    from deixis.training.landmarks import train_landmark_classifier

    with pytest.raises(MissingDependencyError, match=r"pip install 'deixis\[train\]'"):
        train_landmark_classifier("any.csv")  # said before any file is read
    # the shipped classifier needs numpy only: run it where importing torch fails
    code = ("import sys; sys.modules['torch'] = None\n"
            "import numpy as np\n"
            "from deixis.perception.gesture import LandmarkGestureClassifier\n"
            "p = LandmarkGestureClassifier().predict_landmarks(np.random.default_rng(0).normal(size=(3, 21, 2)))\n"
            "assert p.shape == (3,) and np.all((p >= 0) & (p <= 1))\n"
            "assert 'torch' not in [m for m in sys.modules if sys.modules[m] is not None]\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
