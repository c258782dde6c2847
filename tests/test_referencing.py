"""The second system's chain on 3D skeletons: JSON Lines in, episodes and targets out."""

import json

import numpy as np
import pytest

from deixis.cli import main
from deixis.errors import InputError
from deixis.experiments.simulate import Subject, e1_layout, simulate_trials
from deixis.io.skeletons import (
    SkeletonFrame,
    SkeletonPerson,
    read_skeleton_jsonl,
    write_skeleton_jsonl,
)


def _session(path, calibration: bool, seed=0, user="anna"):
    lay = e1_layout()
    trials = simulate_trials(lay, [Subject(user, 1.0, 1.0, -2.0)], n_iterations=1, n_calibration=2, seed=seed)
    frames, t0 = [], 0.0
    for tr in trials:
        # ceiling tasks only: the ray's first plane is then the task's plane
        if tr.calibration != calibration or not tr.target.startswith("C"):
            continue
        for k, j in enumerate(tr.joints):
            frames.append(SkeletonFrame(t0 + tr.times[k], (SkeletonPerson(7, j, tr.target, user),)))
        for k in range(6):  # nobody for a moment between trials
            frames.append(SkeletonFrame(t0 + tr.times[-1] + 0.05 * (k + 1), ()))
        t0 += tr.times[-1] + 0.5
    write_skeleton_jsonl(path, frames)
    return lay


def _scene_yaml(lay, path):
    import yaml

    data = {"planes": [{"name": p.name, "point": p.point.tolist(), "normal": p.normal.tolist()} for p in lay.scene.planes],
            "targets": [{"id": t.id, "plane": t.plane, "center": t.center.tolist(), "size": list(t.size)}
                        for t in lay.scene.targets]}
    path.write_text(yaml.safe_dump(data))
    return path


def test_targets_and_calibrate_cli(tmp_path, capsys):
    lay = _session(tmp_path / "cal.jsonl", calibration=True)
    _session(tmp_path / "main.jsonl", calibration=False, seed=1)
    scene = _scene_yaml(lay, tmp_path / "scene.yaml")
    assert main(["calibrate", "--keypoints", str(tmp_path / "cal.jsonl"), "--scene", str(scene),
                 "--out", str(tmp_path / "prof.json")]) == 0
    assert "calibrated 1 user(s)" in capsys.readouterr().out
    assert main(["targets", "--keypoints", str(tmp_path / "main.jsonl"), "--scene", str(scene),
                 "--out", str(tmp_path / "raw.jsonl")]) == 0
    assert main(["targets", "--keypoints", str(tmp_path / "main.jsonl"), "--scene", str(scene),
                 "--calibration", str(tmp_path / "prof.json"), "--out", str(tmp_path / "cal_out.jsonl")]) == 0
    raw = [json.loads(x) for x in (tmp_path / "raw.jsonl").read_text().splitlines()]
    cal = [json.loads(x) for x in (tmp_path / "cal_out.jsonl").read_text().splitlines()]
    assert len(raw) == len(cal) == 5  # one episode per main (ceiling) trial
    for key in ("person", "t_start", "t_end", "arm", "ray_model", "origin", "direction", "hit", "plane",
                "target", "probabilities", "deviation_m"):
        assert key in raw[0]
    assert raw[0]["arm"] == "right" and raw[0]["person"] == 7
    dev_raw = np.mean([r["deviation_m"] for r in raw])
    dev_cal = np.mean([r["deviation_m"] for r in cal])
    assert dev_cal < 0.6 * dev_raw  # calibration removes the shoulder-wrist ray's systematic error
    assert sum(r["target"] == r["true_target"] for r in cal) >= 4


def test_jsonl_errors_name_the_line(tmp_path):
    p = tmp_path / "k.jsonl"
    p.write_text('{"t": 0.0, "people": []}\n{"t": 1.0, "people": [{"joints": {"right_knee": [0, 0, 1]}}]}\n')
    with pytest.raises(InputError, match=r"line 2 people\[0\]: unknown joint 'right_knee'"):
        list(read_skeleton_jsonl(p))
    p.write_text('{"t": 1.0, "people": []}\n{"t": 0.5, "people": []}\n')
    with pytest.raises(InputError, match="line 2: timestamps out of order"):
        list(read_skeleton_jsonl(p))
    p.write_text('{"t": 0, "people": [{"joints": {"nose": [0, "a", 1]}}]}\n')
    with pytest.raises(InputError, match="joint 'nose' must be"):
        list(read_skeleton_jsonl(p))
    p.write_text("{nope\n")
    with pytest.raises(InputError, match="line 1: not valid JSON"):
        list(read_skeleton_jsonl(p))


def test_experiment_cli_json_keys(tmp_path, capsys):
    out = tmp_path / "e1.json"
    assert main(["experiment", "e1", "--iterations", "1", "--no-hand-geometry", "--json", str(out),
                 "--models", "shoulder_wrist,eye_fingertip"]) == 0
    text = capsys.readouterr().out
    assert "Table 4-2" in text and "shoulder_wrist" in text
    res = json.loads(out.read_text())
    sw = res["ray_models"]["shoulder_wrist"]
    for k in ("f1_mean", "precision_mean", "recall_mean", "per_target", "deviation_m"):
        assert k in sw
    for kind in ("raw", "calibrated"):
        assert {"mean", "sd", "horizontal_mean", "vertical_mean"} <= set(sw["deviation_m"][kind])
    assert set(sw["per_target"]) == {f"C{i}" for i in range(1, 6)} | {f"W{i}" for i in range(1, 6)}
    assert sw["deviation_m"]["calibrated"]["mean"] < sw["deviation_m"]["raw"]["mean"]
    assert res["ray_models"]["eye_fingertip"]["f1_mean"] > sw["f1_mean"]


@pytest.mark.slow
def test_experiment_with_hand_geometry_runs(tmp_path):
    from deixis.experiments import run_experiment

    res = run_experiment("e2", n_iterations=1, conditions=["2m_90deg"], models=["shoulder_wrist", "hand_geometry", "fused"])
    hg = res["ray_models"]["hand_geometry"]
    assert hg["trials"] == 9 and hg["failed"] < 9
    assert "fused" in res["ray_models"]
