import itertools
import json

import pytest

from deixis.errors import InputError
from deixis.outputs.jsonl import JsonlEventSink
from deixis.pipeline import Pipeline, PipelineConfig, load_config, pipeline_from_config
from deixis.sources.base import SourceItem
from deixis.sources.synthetic import SyntheticSequenceSource, demo_scene


@pytest.fixture(scope="module")
def scene_file(tmp_path_factory):
    from deixis.demo import _write_scene

    p = tmp_path_factory.mktemp("sc") / "scene.yaml"
    _write_scene(demo_scene(), p)
    return p


def test_episodes_targets_and_heartbeats(scene_file, tmp_path):
    cfg = PipelineConfig(detector="truth", gesture="truth", ray_models=("fused", "hand_geometry", "shoulder_wrist"),
                         scene=str(scene_file))
    src = SyntheticSequenceSource(demo_scene(), frames=110)
    sink = JsonlEventSink(tmp_path / "e.jsonl")
    with pipeline_from_config(cfg) as p:  # reads the scene file the config names
        results = list(p.run(src, [sink]))
    sink.close()
    events = [json.loads(x) for x in (tmp_path / "e.jsonl").read_text().splitlines()]
    kinds = [e["event"] for e in events]
    assert kinds.count("heartbeat") == 110  # every frame, also those without pointing
    ended = [e for e in events if e["event"] == "episode_ended"]
    assert [e["target"] for e in ended] == ["W1", "W2"]  # the schedule: W1 then W2
    assert kinds.index("episode_started") < kinds.index("episode_ended")
    quiet = [r for r in results if r.frame is not None and not r.rays]
    assert quiet and all(any(e.kind == "heartbeat" for e in r.events) for r in quiet)
    assert {"detect", "classify", "lift", "direction", "resolve", "episodes", "total"} <= set(results[50].timing_ms)


def test_stages_not_needed_are_not_run(scene_file):
    # the gesture alone decides and only hand rays are asked for: no pose, no 3D lift
    cfg = PipelineConfig(detector="truth", gesture="truth", ray_models=("hand_geometry",), arm_decision="gesture")
    src = SyntheticSequenceSource(demo_scene(), frames=20)
    with Pipeline(cfg) as p:
        res = list(p.run(src))
    assert all(r.skeletons == {} for r in res)
    assert not cfg.needs_pose and PipelineConfig(ray_models=("fused",), arm_decision="gesture").needs_pose
    assert PipelineConfig(ray_models=("hand_geometry",)).needs_pose  # the kinematic decision needs the arm


def test_bad_frames_are_counted_and_the_run_goes_on():
    src = list(SyntheticSequenceSource(demo_scene(), frames=12))
    broken = src[:5] + [SourceItem(5, src[5].timestamp, None, "unreadable depth")] + src[6:]
    with Pipeline(PipelineConfig(detector="truth", gesture="truth")) as p:
        res = list(p.run(broken))
        assert p.frames_dropped == 1
    assert len([r for r in res if r.frame is not None]) == 11
    assert res[5].error == "unreadable depth"


def test_episodes_ended_by_the_source_end_carry_the_last_frame():
    # an episode still open when the source ends is closed at the last frame processed: its index
    # and time, also after dropped frames (the frame count was used, 28 here, a frame never seen)
    src = list(itertools.islice(SyntheticSequenceSource(demo_scene(), frames=60), 30))  # a 40-frame gesture cut
    broken = src[:3] + [SourceItem(i, src[i].timestamp, None, "unreadable colour") for i in (3, 4)] + src[5:]
    cfg = PipelineConfig(detector="truth", gesture="truth", ray_models=("fused", "hand_geometry", "shoulder_wrist"))
    with Pipeline(cfg) as p:
        res = list(p.run(broken))
    ended = [e for e in res[-1].events if e.kind == "episode_ended"]
    assert ended, "the schedule points through frame 29: an episode is open at the end"
    assert all(e.frame_index == 29 == res[-1].index and e.t == res[-1].timestamp for e in ended)
    assert p.frames_seen == 28


def test_config_file_and_errors(tmp_path):
    p = tmp_path / "c.yaml"
    p.write_text("ray_models: [fused, hand_geometry]\nmax_gap: 5\n")
    cfg = load_config(p)
    assert cfg.ray_models == ("fused", "hand_geometry") and cfg.max_gap == 5 and cfg.primary == "fused"
    assert cfg.override(max_gap=2, method=None).max_gap == 2
    p.write_text("ray_model: fused\n")
    with pytest.raises(InputError, match="line 1: unknown key 'ray_model'"):
        load_config(p)
    p.write_text("ray_models: [laser]\n")
    with pytest.raises(InputError, match="ray_models must be a non-empty list"):
        load_config(p)
    with pytest.raises(InputError, match="does not exist"):
        load_config(tmp_path / "none.yaml")
    p.write_text("method: keypoint_refned\n")  # a typo: refused at load, not a silently missing ray
    with pytest.raises(InputError, match=r"c.yaml: pipeline config: method must be one of \[.*'keypoint_refined'"):
        load_config(p)
    with pytest.raises(InputError, match="method must be one of"):
        PipelineConfig().override(method="foo")
    assert PipelineConfig().override(method="pca").method == "pca"


def test_truth_detector_needs_annotations():
    frame = next(iter(SyntheticSequenceSource(demo_scene(), frames=1))).frame
    with pytest.raises(InputError, match="needs a source that provides detections"):
        Pipeline(PipelineConfig(detector="truth")).process(frame)


def test_memory_stays_bounded_over_a_long_run():
    """Per-episode buffers are capped and idle trackers dropped: state does not grow."""
    cfg = PipelineConfig(detector="truth", gesture="truth", max_episode_frames=50)
    items = list(SyntheticSequenceSource(demo_scene(), frames=45))
    with Pipeline(cfg) as p:
        for k in range(6):  # the same frames again and again, a long session
            for it in items:
                p.process(it.frame, index=k * 45 + it.index, detections=it.detections, gestures=it.gestures)
        assert len(p.episodes) <= 2
        assert all(len(tr.active.t) <= 50 for tr in p.episodes.values() if tr.active is not None)


def test_four_people_both_hands_each_get_their_own_tracks_and_events(scene_file):
    people = [(2.4, 1.3), (2.6, 0.45), (2.5, -0.45), (2.4, -1.3)]
    src = SyntheticSequenceSource(demo_scene(), frames=64, people=people, both_hands=True, camera_xy=(-1.2, 0.0),
                                  gesture_frames=16, rest_frames=4)
    cfg = PipelineConfig(detector="truth", gesture="truth", ray_models=("hand_geometry",))
    with Pipeline(cfg, scene=demo_scene()) as p:
        events = [e for r in p.run(src) for e in r.events if e.kind == "episode_ended"]
    keys = {(e.data.person, e.data.arm) for e in events}
    assert {k[0] for k in keys} == {0, 1, 2, 3}
    assert {"left", "right"} <= {k[1] for k in keys}


def test_the_pipeline_takes_objects_and_reads_no_files(scene_file):
    cfg = PipelineConfig(detector="truth", gesture="truth", scene=str(scene_file))
    with pytest.raises(InputError, match=r"takes the scene as an object.*pipeline_from_config"):
        Pipeline(cfg)
    with pytest.raises(InputError, match="takes the calibration as an object"):
        Pipeline(PipelineConfig(calibration="profiles.json"))
    with pipeline_from_config(cfg) as p:
        assert [t.id for t in p.scene.targets] == [t.id for t in demo_scene().targets]
        assert p.profiles is None
