"""Detection one frame ahead (deixis.pipeline.ahead): the same results as frame by frame, on
real frames with the real MediaPipe detector, and the items passed through untouched when no
detector is needed."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from deixis.pipeline import Pipeline, PipelineConfig
from deixis.pipeline.ahead import detect_ahead
from deixis.sources.synthetic import SyntheticSequenceSource


def test_items_with_their_own_detections_pass_through_without_a_detector():
    items = list(SyntheticSequenceSource(frames=3))
    asked = []
    out = list(detect_ahead(items, lambda: asked.append(1)))
    assert [it for it, _ in out] == items and all(f is None for _, f in out)
    assert asked == []  # the detector is not even built when every item brings detections
    assert [f for _, f in detect_ahead(items, lambda: None, enabled=False)] == [None] * 3


def _summary(res):
    return ([p.box.xyxy for p in res.people], [(a.person, a.arm, a.pointing) for a in res.arms],
            [(r.person, r.arm, r.model, np.round(r.direction_cam, 9).tolist()) for r in res.rays])


@pytest.mark.slow
def test_run_with_detection_ahead_matches_frame_by_frame_on_real_frames(sample_data):
    pytest.importorskip("mediapipe")
    from deixis.sources.files import ImageFolderSource

    folder = sample_data / "realsense-two-people-pointing"
    items = list(itertools.islice(iter(ImageFolderSource(folder)), 8))
    with Pipeline(PipelineConfig()) as pipe:
        ahead = list(pipe.run(items))
    with Pipeline(PipelineConfig()) as pipe:
        one_by_one = [pipe.process(it.frame, index=it.index) for it in items]
    assert len(ahead) == len(one_by_one) == 8
    assert any(r.rays for r in one_by_one)  # people point in these frames
    for a, b in zip(ahead, one_by_one, strict=True):
        assert _summary(a) == _summary(b)
        assert a.timing_ms["detect"] > 1.0 and a.timing_ms["total"] >= a.timing_ms["detect"]
