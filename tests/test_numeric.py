"""The exact stand-ins of :mod:`deixis._numeric` give numpy's own numbers, bit for bit.

They rest on how numpy orders its sums (e.g. a reduction over a short last axis adds left to
right); these tests fail, rather than the estimates drifting, should a numpy release change it.
"""

import numpy as np
import pytest

from deixis._numeric import mean0, median, norm3, norms3, partitioned, sub_rows


def _points(rng: np.random.Generator, n: int, d: int = 3) -> np.ndarray:
    # mixed magnitudes and offsets, so that the order of the sums matters
    return rng.normal(size=(n, d)) * 10.0 ** rng.uniform(-5, 2, (n, d)) + rng.uniform(-2, 3, d)


@pytest.mark.parametrize("n", [1, 2, 3, 7, 8, 9, 130, 1000, 1266, 6329])
def test_row_helpers_equal_numpy(n):
    rng = np.random.default_rng(n)
    for strided in (False, True):
        x = _points(rng, 2 * n)[::2] if strided else _points(rng, n)
        v = rng.normal(size=3)
        assert np.array_equal(norms3(x), np.linalg.norm(x, axis=1))
        assert np.array_equal(sub_rows(x, v), x - v)
        assert np.array_equal(mean0(x), x.mean(axis=0))
        assert np.array_equal(mean0(x[:, :2]), x[:, :2].mean(axis=0))
        assert mean0(x[:, 0]) == x[:, 0].mean()


@pytest.mark.parametrize("n", [1, 2, 3, 4, 101, 14043, 15000])
@pytest.mark.parametrize("dtype", [np.float32, np.float64])
def test_median_and_partition_equal_numpy(n, dtype):
    rng = np.random.default_rng(n)
    x = rng.uniform(0.3, 5.0, 2 * n).astype(dtype)[::2]
    assert median(x) == float(np.median(x))
    k = n // 3
    assert np.array_equal(partitioned(x, k), np.partition(x, k))
    assert np.array_equal(partitioned(x, (k, min(k + 1, n - 1))), np.partition(x, (k, min(k + 1, n - 1))))


def test_norm3_equals_numpy_in_the_vectors_precision():
    rng = np.random.default_rng(0)
    for dtype in (np.float64, np.float32):
        for _ in range(200):
            v = (rng.normal(size=3) * 10.0 ** rng.uniform(-4, 3)).astype(dtype)
            assert norm3(v) == float(np.linalg.norm(v))
            assert np.array_equal(v / norm3(v), v / np.linalg.norm(v))


@pytest.mark.parametrize("x", [-3.0, -1.0, -0.25, -0.0, 0.0, 0.5, 1.0, 1.0 + 1e-16, 7.0, float("inf"), float("-inf")])
def test_clip_unit_equals_numpy(x):
    from deixis._numeric import clip_unit

    assert clip_unit(x) == float(np.clip(x, -1.0, 1.0))
    assert np.isnan(clip_unit(float("nan")))
