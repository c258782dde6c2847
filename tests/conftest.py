"""Shared fixtures: synthetic hand clouds, rendered RGB-D scenes, real sample data."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

from deixis.camera import Camera, Intrinsics

ROOT = Path(__file__).resolve().parents[1]


def sample_data_dir() -> Path:
    """``$DEIXIS_SAMPLE_DATA`` or ``../shared/data`` beside the repository."""
    env = os.environ.get("DEIXIS_SAMPLE_DATA")
    return Path(env) if env else ROOT.parent / "shared" / "data"


@pytest.fixture
def sample_data() -> Path:
    d = sample_data_dir()
    if not d.is_dir():
        pytest.skip(f"real sample data not found at {d} (set DEIXIS_SAMPLE_DATA)")
    return d


@pytest.fixture
def intr() -> Intrinsics:
    return Intrinsics(525.0, 525.0, 319.5, 239.5, 640, 480)


@pytest.fixture
def camera(intr: Intrinsics) -> Camera:
    return Camera(intr)


def make_hand_cloud(rng: np.random.Generator, *, finger_len: float = 0.09, n_finger: int = 300,
                    n_fist: int = 700, center: tuple[float, float, float] = (0.0, 0.0, 1.0),
                    noise_m: float = 0.0) -> np.ndarray:
    """A one-finger hand as a point cloud: fist box behind x=0, finger along +x.

    Returns (N, 3) points in metres; the true pointing direction is +x.
    """
    t = rng.uniform(0, finger_len, n_finger)
    ang = rng.uniform(0, 2 * np.pi, n_finger)
    finger = np.c_[t, 0.009 * np.cos(ang), 0.009 * np.sin(ang)]
    fist = np.c_[rng.uniform(-0.09, 0.0, n_fist), rng.uniform(-0.045, 0.02, n_fist),
                 rng.uniform(-0.03, 0.03, n_fist)]
    pts = np.r_[finger, fist] + np.asarray(center)
    if noise_m:
        pts = pts + rng.normal(0, noise_m, pts.shape)
    return pts


@pytest.fixture
def hand_cloud() -> np.ndarray:
    return make_hand_cloud(np.random.default_rng(0))
