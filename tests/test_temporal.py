import numpy as np
import pytest

from deixis.temporal import EpisodeTracker, OneEuroFilter, PersonTracker, stabilise


def test_quartile_rule_uses_the_middle_half():
    d = np.array([[1.0, 0, 0]] * 2 + [[0, 1.0, 0]] * 4 + [[0, 0, 1.0]] * 2)
    o = np.arange(24, dtype=float).reshape(8, 3)
    origin, direction, sl = stabilise(o, d)
    assert (sl.start, sl.stop) == (2, 6)
    assert direction == pytest.approx([0, 1, 0]) and origin == pytest.approx(o[2:6].mean(axis=0))
    _, d3, sl3 = stabilise(o[:3], d[:3])
    assert (sl3.start, sl3.stop) == (0, 3)
    with pytest.raises(ValueError):
        stabilise(np.zeros((0, 3)), np.zeros((0, 3)))


def test_episode_events_with_dropout_tolerance():
    ep = EpisodeTracker(min_frames=2, max_gap=1)
    seq = [1, 1, 1, 0, 1, 1, 0, 0, 0]
    kinds = []
    for t, on in enumerate(seq):
        kinds += [e.kind for e in ep.update(t, np.array([1.0, 0, 0]) if on else None, np.zeros(3))]
    assert kinds == ["started", "updated", "updated", "updated", "ended"]


def test_flush_ends_an_open_episode():
    ep = EpisodeTracker(min_frames=1)
    ep.update(0.0, np.array([1.0, 0, 0]))
    assert [e.kind for e in ep.flush(0.1)] == ["ended"]


def test_one_euro_smooths_and_reports_lag():
    rng = np.random.default_rng(0)
    f = OneEuroFilter(min_cutoff_hz=1.0, beta=0.0)
    truth = np.array([1.0, 0.0, 0.0])
    raw, out = [], []
    for k in range(200):
        x = truth + rng.normal(0, 0.05, 3)
        x /= np.linalg.norm(x)
        raw.append(np.degrees(np.arccos(min(1, x @ truth))))
        y = f.update(k / 30, x)
        out.append(np.degrees(np.arccos(min(1, y @ truth))))
    assert np.mean(out[50:]) < 0.5 * np.mean(raw[50:])
    assert 1 <= OneEuroFilter(1.0, 0.0).lag_frames() <= 30
    assert OneEuroFilter(1.0, 5.0).lag_frames() <= OneEuroFilter(1.0, 0.0).lag_frames()


def test_person_tracker_keeps_ids():
    tr = PersonTracker(gate_m=0.5, max_missed=2)
    a = tr.update(0, [np.array([0.0, 0, 0]), np.array([2.0, 0, 0])])
    b = tr.update(1, [np.array([2.1, 0, 0]), np.array([0.1, 0, 0])])
    assert b == [a[1], a[0]]
    assert tr.update(2, None) == []
    c = tr.update(3, [np.array([5.0, 0, 0])])
    assert c[0] not in a


def test_person_tracker_assigns_optimally():
    tr = PersonTracker(gate_m=0.6)
    a, b = tr.update(0.0, [np.array([0.0, 0, 2]), np.array([0.9, 0, 2])])
    # greedy nearest-first would give the first person A (0.44 m) and leave the second new;
    # the optimal assignment keeps both tracks
    ids = tr.update(0.1, [np.array([0.44, 0, 2]), np.array([-0.5, 0, 2])])
    assert ids == [b, a]
