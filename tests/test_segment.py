import numpy as np
import pytest

from deixis.camera import range_from_z
from deixis.errors import InputError
from deixis.segment import auto_min_points, segment_box


def _scene(intr):
    depth = np.full(intr.shape, 3.0, np.float32)  # wall
    depth[200:260, 300:340] = 1.0  # hand, close
    depth[150:300, 250:400][depth[150:300, 250:400] == 3.0] = 1.8  # body behind the hand
    depth[200:260, 300:340] = 1.0
    return depth


def test_closest_large_segment_wins(intr):
    seg = segment_box(_scene(intr), intr, (290, 190, 350, 270), min_points=100)
    assert seg.ok and len(seg.points_cam) == 60 * 40
    assert np.allclose(seg.points_cam[:, 2], 1.0)
    assert seg.n_candidates == 2


def test_threshold_joins_or_splits(intr):
    depth = np.full(intr.shape, 2.0, np.float32)
    depth[:, 320:] = 2.04  # a 4 cm step: joined at 5 cm, split at 3 cm
    box = (300, 200, 340, 240)
    assert len(segment_box(depth, intr, box, threshold_m=0.05, min_points=10).points_cam) == 1600
    assert len(segment_box(depth, intr, box, threshold_m=0.03, min_points=10).points_cam) == 800


def test_diagonal_pixels_do_not_join(intr):
    depth = np.zeros(intr.shape, np.float32)
    depth[100, 100] = depth[101, 101] = 1.0
    seg = segment_box(depth, intr, (95, 95, 105, 105), min_points=2)
    assert not seg.ok and "largest has 1" in seg.reason


def test_mask_restricts(intr):
    depth = _scene(intr)
    mask = np.zeros(intr.shape, bool)
    mask[150:300, 250:400] = True
    mask[200:260, 300:340] = False  # person mask without the hand
    seg = segment_box(depth, intr, (250, 150, 400, 300), mask=mask, min_points=100)
    assert seg.ok and np.allclose(seg.points_cam[:, 2], 1.8)


def test_range_encoding(intr):
    z = _scene(intr)
    seg_z = segment_box(z, intr, (290, 190, 350, 270), min_points=100)
    seg_r = segment_box(range_from_z(z, intr), intr, (290, 190, 350, 270), encoding="range", min_points=100)
    assert np.allclose(seg_z.points_cam, seg_r.points_cam, atol=1e-5)


@pytest.mark.parametrize(
    ("depth_value", "reason"),
    [(0.0, "no valid depth"), (np.nan, "no valid depth")],
)
def test_empty_and_nan_depth_fail_with_reason(intr, depth_value, reason):
    depth = np.full(intr.shape, depth_value, np.float32)
    seg = segment_box(depth, intr, (10, 10, 50, 50))
    assert not seg.ok and reason in seg.reason
    assert seg.points_cam.shape == (0, 3)


def test_too_small_segment(intr):
    depth = np.zeros(intr.shape, np.float32)
    depth[20:25, 20:25] = 1.0
    seg = segment_box(depth, intr, (0, 0, 100, 100), min_points=300)
    assert not seg.ok and "at least 300 points" in seg.reason


@pytest.mark.parametrize(("box", "match"), [((10, 10, 5, 20), "x1 > x0"), ((900, 0, 950, 10), "outside")])
def test_bad_box(intr, box, match):
    with pytest.raises(InputError, match=match):
        segment_box(np.ones(intr.shape, np.float32), intr, box)


def test_shape_mismatch(intr):
    with pytest.raises(InputError, match="like the camera"):
        segment_box(np.ones((10, 10), np.float32), intr, (0, 0, 5, 5))


def test_auto_min_points_scales_with_distance(intr):
    assert auto_min_points(1.0, intr) == 300
    assert auto_min_points(4.0, intr) == 21
    assert auto_min_points(10.0, intr) == 15
    assert auto_min_points(float("nan"), intr) == 300


def test_reference_score_prefers_close_over_slightly_larger(intr):
    depth = np.full(intr.shape, 0.0, np.float32)
    depth[100:120, 100:120] = 1.0   # 400 px at 1 m: score 400
    depth[100:120, 130:151] = 2.0   # 420 px at 2 m: score 210
    seg = segment_box(depth, intr, (90, 90, 160, 130), min_points=50)
    assert np.allclose(seg.points_cam[:, 2], 1.0)
    assert seg.score == pytest.approx(400.0)


def test_scores_nearest_versus_reference(intr):
    """A small near hand in front of a large far wall: the reference's sum of 1/z picks the
    wall, ``nearest`` (the default) the hand."""
    depth = np.full(intr.shape, 4.0, np.float32)
    depth[200:215, 300:330] = 2.0  # 450 px hand at 2 m: score 225; wall in the box: 2750 px * 0.25
    box = (280, 180, 350, 240)
    ref = segment_box(depth, intr, box, score="inverse_depth", min_points=50)
    near = segment_box(depth, intr, box, min_points=50)
    assert np.allclose(ref.points_cam[:, 2], 4.0)
    assert np.allclose(near.points_cam[:, 2], 2.0) and len(near.points_cam) == 450
    with pytest.raises(InputError, match="score must be one of"):
        segment_box(depth, intr, box, score="biggest")
