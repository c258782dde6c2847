"""Live-source faults: a fault-injecting source (a real source with faults on a schedule)."""

import time

import pytest

from deixis.errors import InputError
from deixis.pipeline import Pipeline, PipelineConfig
from deixis.sources.faults import FaultInjectingSource, RetryingSource
from deixis.sources.synthetic import SyntheticSequenceSource, demo_scene


@pytest.fixture(scope="module")
def frames():
    return list(SyntheticSequenceSource(demo_scene(), frames=30))


def test_drops_delays_corruption_and_disconnects_are_survived(frames):
    faulty = FaultInjectingSource(iter(frames), {2: "drop", 5: "corrupt", 8: "delay:0.3", 12: "disconnect:2"})
    live = RetryingSource(lambda: faulty, max_retries=5, backoff_s=0.01)
    t0 = time.monotonic()
    with Pipeline(PipelineConfig(detector="truth", gesture="truth")) as p:
        p.stall_s = 0.2
        results = list(p.run(live))
        dropped = p.frames_dropped
    assert time.monotonic() - t0 >= 0.3  # the delayed frame waited
    good = [r for r in results if r.frame is not None]
    assert len(good) == 30 - 3  # drop, corrupt and the frame at the disconnect are lost
    assert dropped == 3 + 2  # and the two failed reads while disconnected
    assert live.reconnects == 1 and not live.gave_up
    beats = [e for r in results for e in r.events if e.kind == "heartbeat"]
    assert beats[-1].data.frames_dropped == 5
    assert any("disconnected" in (b.data.error or "") for b in beats)


def test_a_stall_is_reported():
    src = FaultInjectingSource(iter(list(SyntheticSequenceSource(demo_scene(), frames=4))), {1: "disconnect:3"})
    live = RetryingSource(lambda: src, max_retries=5, backoff_s=0.15)
    with Pipeline(PipelineConfig(detector="truth", gesture="truth")) as p:
        p.stall_s = 0.2
        beats = [e for r in p.run(live) for e in r.events if e.kind == "heartbeat"]
    assert any(b.data.stalled for b in beats)


def test_gives_up_after_bounded_retries():
    class Dead:
        def __iter__(self):
            raise __import__("deixis").SourceError("no device")
            yield  # pragma: no cover

    live = RetryingSource(Dead, max_retries=3, backoff_s=0.01, max_backoff_s=0.02)
    t0 = time.monotonic()
    items = list(live)
    assert len(items) == 3 and all(i.frame is None for i in items) and live.gave_up
    assert time.monotonic() - t0 < 1.0  # the back-off is bounded


def test_unknown_fault():
    with pytest.raises(InputError, match="unknown fault 'melt'"):
        FaultInjectingSource([], {0: "melt"})
