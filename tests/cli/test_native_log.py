import subprocess
import sys
from pathlib import Path

import pytest

from deixis.cli.native_log import NATIVE_LINE


@pytest.mark.parametrize(
    ("line", "native"),
    [
        (b"W0000 00:00:1734270000.123456    4242 inference_feedback_manager.cc:114] Feedback", True),
        (b"INFO: Created TensorFlow Lite XNNPACK delegate for CPU.", True),
        (b"[ WARN:0@0.906] global grfmt_png.cpp:779 readFromStreamOrBuffer PNG input buffer is incomplete", True),
        (b"libpng error: PNG input buffer is incomplete", True),
        (b"WARNING deixis.pipeline.streaming: frame 2 dropped: 00022: colour image x.png could not be decoded", False),
        (b"deixis run: bad input: image folder x: expected color/ and depth/ sub-folders", False),
    ],
)
def test_which_lines_are_native(line, native):
    assert bool(NATIVE_LINE.match(line)) is native


def test_a_truncated_png_gives_deixis_message_only(sample_data, tmp_path):
    # the console script filters fd 2: OpenCV's and libpng's lines about the file are not shown
    script = Path(sys.executable).with_name("deixis")
    if not script.is_file():
        pytest.skip("the deixis console script is not installed")
    rec = sample_data / "realsense-two-people-pointing"
    (tmp_path / "c.png").write_bytes((rec / "color" / "00022.png").read_bytes()[:20000])
    cmd = [str(script), "estimate", "--color", str(tmp_path / "c.png"), "--depth", str(rec / "depth" / "00022.png"),
           "--camera", str(rec / "camera.json"), "--hand-box", "10,10,30,30"]
    quiet = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert quiet.returncode == 2
    assert quiet.stderr.strip().splitlines() == [
        f"deixis estimate: bad input: colour image {tmp_path / 'c.png'} could not be decoded (truncated or not an image)"]
    loud = subprocess.run([*cmd, "-v"], capture_output=True, text=True, timeout=120)
    assert loud.returncode == 2 and "libpng error" in loud.stderr
