"""Per-frame results: `deixis run FOLDER --frames-out` on real frames (shipped in the package)."""

import json

from deixis.cli import main
from deixis.demo_real import sample_recording


def test_frames_out_on_real_frames(tmp_path):
    out = tmp_path / "frames.jsonl"
    assert main(["run", str(sample_recording()), "--frames-out", str(out), "--quiet"]) == 0
    recs = [json.loads(line) for line in out.read_text().splitlines()]
    assert len(recs) == 8  # one per frame, no extra end-of-source record
    for r in recs:
        assert {"frame", "t", "people", "hands", "arms", "rays"} <= set(r)
        assert len(r["people"]) == 2 and all({"id", "box"} <= set(p) for p in r["people"])
        for h in r["hands"]:
            assert {"box", "handedness", "gesture", "gesture_score", "person"} <= set(h)
        for a in r["arms"]:
            assert {"person", "arm", "elbow_angle_deg", "pointing", "why"} <= set(a)
        for ray in r["rays"]:
            assert {"person", "arm", "ray_model", "origin_cam", "direction_cam", "origin", "direction",
                    "sigma_deg", "target"} <= set(ray)
            assert abs(sum(x * x for x in ray["direction_cam"]) - 1) < 1e-4
    # the seated man points with his right arm in every shipped frame
    assert sum(any(a["pointing"] and a["arm"] == "right" for a in r["arms"]) for r in recs) == 8
    assert main(["run", str(sample_recording()), "--frames-out", str(out), "--quiet"]) == 2  # no overwrite
