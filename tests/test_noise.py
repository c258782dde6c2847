import math

import numpy as np
import pytest

from deixis.direction.hand_geometry import principal_axes
from deixis.errors import InputError
from deixis.noise import (
    ConstantNoise,
    KinectNoise,
    RealSenseD4xxNoise,
    davis_kahan_bound,
    get_noise_model,
    incidence_angles,
    sigma_star,
    weyl_bound,
)
from tests.conftest import make_hand_cloud


def test_kinect_model_matches_eq6():
    m = KinectNoise()
    assert m.sigma(np.array([0.4]))[0] == pytest.approx(0.0012)
    assert m.sigma(np.array([4.5]))[0] == pytest.approx(0.0012 + 0.0019 * 4.1**2)
    # the seed quotes sigma* = 0.0335 m over 0.5-4.5 m; the formula gives 0.0331 m head-on
    # and 0.0362 m at 80 deg incidence (the seed's figure ignores the angle term there)
    assert m.sigma(np.array([4.5]), 0.0)[0] == pytest.approx(0.0335, abs=0.0005)
    assert m.sigma(np.array([4.5]), np.radians(80.0))[0] == pytest.approx(0.0362, abs=0.0002)
    # the incidence term only beyond 60 deg
    assert m.sigma(np.array([2.0]), np.radians(59.0))[0] == m.sigma(np.array([2.0]), 0.0)[0]
    assert m.sigma(np.array([2.0]), np.radians(70.0))[0] > m.sigma(np.array([2.0]), 0.0)[0]


def test_realsense_grows_quadratically():
    m = RealSenseD4xxNoise()
    s1, s2 = m.sigma(np.array([1.0, 2.0]))
    assert s2 / s1 == pytest.approx(4.0)
    assert s1 == pytest.approx(0.08 / (424 * 0.05))


def test_model_registry():
    assert isinstance(get_noise_model("constant"), ConstantNoise)
    with pytest.raises(InputError, match="unknown noise model 'lidar'; expected one of"):
        get_noise_model("lidar")


def test_incidence_angles():
    pts = np.array([[0, 0, 2.0]])
    assert incidence_angles(pts, np.array([0, 0, 1.0]))[0] == pytest.approx(0.0)
    assert incidence_angles(pts, np.array([1.0, 0, 0]))[0] == pytest.approx(math.pi / 2)


def test_sigma_star_is_segment_maximum():
    pts = np.array([[0, 0, 1.0], [0, 0, 3.0]])
    assert sigma_star(pts, "kinect") == pytest.approx(0.0012 + 0.0019 * 2.6**2)
    assert math.isnan(sigma_star(np.zeros((0, 3))))


def test_bounds():
    assert weyl_bound(0.01) == pytest.approx(1e-4)
    b = davis_kahan_bound(np.array([1e-3, 1e-4, 1e-5]), 0.01)
    assert b.informative and b.bound_deg == pytest.approx(math.degrees(math.asin(1e-4 / 9e-4)))
    u = davis_kahan_bound(np.array([1e-3, 1e-3, 1e-5]), 0.01)
    assert not u.informative and u.bound_deg == 90.0
    big = davis_kahan_bound(np.array([2e-3, 1e-3, 1e-5]), 0.04)
    assert not big.informative and big.ratio > 1


def test_bound_rejects_bad_input():
    with pytest.raises(InputError, match=r"shape \(3,\)"):
        davis_kahan_bound(np.array([1.0, 2.0]), 0.1)
    with pytest.raises(InputError, match="sigma_star_m"):
        davis_kahan_bound(np.array([3.0, 2.0, 1.0]), float("nan"))


def _bound_trials(sigma, trials=300, seed=11):
    rng = np.random.default_rng(seed)
    held_seed = held = 0
    for _ in range(trials):
        clean = make_hand_cloud(rng, n_finger=200, n_fist=500)
        _, _, vecs = principal_axes(clean)
        noisy = clean + rng.normal(0, sigma, clean.shape)
        _, lam_n, vecs_n = principal_axes(noisy)
        b = davis_kahan_bound(lam_n, sigma, n_points=len(noisy))
        err = math.degrees(math.acos(min(1.0, abs(float(vecs[:, 0] @ vecs_n[:, 0])))))
        held_seed += err <= b.bound_seed_deg
        held += err <= b.bound_deg
    return held_seed / trials, held / trials


@pytest.mark.parametrize(
    ("sigma", "seed_rate_range"),
    # measured: eq. 5 alone holds in 14% / 47% / 96% / 100% of trials at 1 / 2 / 5 / 10 mm
    [(0.001, (0.05, 0.3)), (0.002, (0.3, 0.65)), (0.005, (0.9, 1.0)), (0.01, (0.98, 1.0))],
)
def test_davis_kahan_bound_holds_empirically(sigma, seed_rate_range):
    """On hand clouds with known Gaussian noise the true v1 error stays under the bound."""
    seed_rate, rate = _bound_trials(sigma)
    assert seed_rate_range[0] <= seed_rate <= seed_rate_range[1]
    assert rate >= 0.99
