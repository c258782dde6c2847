import json
import subprocess
import sys

import cv2
import numpy as np
import pytest

from deixis.cli import main
from deixis.io.cameras import save_camera
from deixis.synth import render_pointing_scene


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("est")
    s = render_pointing_scene(seed=31, band="far", form="one_finger")
    cv2.imwrite(str(d / "c.png"), cv2.cvtColor(s.frame.color, cv2.COLOR_RGB2BGR))
    cv2.imwrite(str(d / "d.png"), np.round(s.frame.depth * 1000).astype(np.uint16))
    save_camera(s.frame.camera, d / "cam.json")
    hb = ",".join(map(str, s.truth.hand_box.xyxy))
    pb = ",".join(map(str, s.truth.person_box.xyxy))
    return d, hb, pb, s


def test_json_output(files, capsys):
    d, hb, pb, s = files
    rc = main(["estimate", "--color", str(d / "c.png"), "--depth", str(d / "d.png"),
               "--camera", str(d / "cam.json"), "--hand-box", hb, "--human-box", pb, "--json"])
    assert rc == 0
    out = json.loads(capsys.readouterr().out)
    for key in ("status", "reason", "direction", "origin", "sign_resolved", "bound_deg", "points", "time_ms"):
        assert key in out
    assert out["status"] == "ok" and out["sign_resolved"] is True
    assert np.linalg.norm(out["direction"]) == pytest.approx(1.0)
    err = np.degrees(np.arccos(abs(np.dot(out["direction"], s.truth.hand.direction))))
    assert err < 30


def test_text_output(files, capsys):
    d, hb, _, _ = files
    assert main(["estimate", "--color", str(d / "c.png"), "--depth", str(d / "d.png"),
                 "--camera", str(d / "cam.json"), "--hand-box", hb]) == 0
    out = capsys.readouterr().out
    assert "direction (camera frame)" in out and "noise bound" in out
    assert "sign resolved (arm)" in out or "unresolved" in out


@pytest.mark.parametrize(
    ("args", "match"),
    [
        (["--hand-box", "1,2,3"], "4 numbers"),
        (["--hand-box", "10,10,5,20"], "x1 > x0"),
        (["--hand-box", "900,0,950,10"], "outside the image"),
    ],
)
def test_bad_boxes_exit_2(files, capsys, args, match):
    d, _, _, _ = files
    rc = main(["estimate", "--color", str(d / "c.png"), "--depth", str(d / "d.png"),
               "--camera", str(d / "cam.json"), *args])
    err = capsys.readouterr().err
    assert rc == 2 and match in err and "Traceback" not in err


def test_missing_camera_and_size_mismatch(files, tmp_path, capsys):
    d, hb, _, _ = files
    assert main(["estimate", "--color", str(d / "c.png"), "--depth", str(d / "d.png"),
                 "--camera", str(tmp_path / "none.json"), "--hand-box", hb]) == 2
    assert "does not exist" in capsys.readouterr().err
    cv2.imwrite(str(tmp_path / "small.png"), np.zeros((10, 10), np.uint16))
    assert main(["estimate", "--color", str(d / "c.png"), "--depth", str(tmp_path / "small.png"),
                 "--camera", str(d / "cam.json"), "--hand-box", hb]) == 2
    assert "same size" in capsys.readouterr().err


def test_console_script_runs_and_debug_shows_traceback(files, tmp_path):
    d, hb, _, _ = files
    cmd = [sys.executable, "-m", "deixis.cli", "--debug", "estimate", "--color", str(d / "c.png"),
           "--depth", str(tmp_path / "nope.png"), "--camera", str(d / "cam.json"), "--hand-box", hb]
    r = subprocess.run(cmd, capture_output=True, text=True)
    assert r.returncode == 2 and "Traceback" in r.stderr


def test_unregistered_azure_kinect_capture(sample_data, capsys):
    # the real Azure Kinect capture: 1280x720 colour, 640x576 depth, its factory calibration.json;
    # depth is registered to colour (it was refused: "expected registered images of the same size")
    folder = sample_data / "azure-kinect-capture"
    args = ["estimate", "--color", str(folder / "derived_color_1280x720.png"),
            "--depth", str(folder / "derived_depth_640x576_mm_uint16.png"),
            "--camera", str(folder / "calibration.json"), "--hand-box", "330,420,470,640", "--json"]
    assert main(args) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["status"] == "ok" and out["points"] > 1000
    assert 0.2 < out["origin"][2] < 1.5  # the mug on the desk, in the colour camera's frame
