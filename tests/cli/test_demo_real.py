"""The demo's real act on the frames shipped inside the package (what `pip install` alone has)."""

from deixis.demo_real import run_real_demo, sample_recording


def test_real_demo_on_shipped_frames(tmp_path):
    rep = run_real_demo(tmp_path, sample_recording())
    assert rep["frames"] == 8 and rep["pointing_frames"] == 8
    assert any(n == "wall" for n, _ in rep["planes"]) and rep["targets"] == 6
    assert rep["episodes"], "no pointing episode on real frames"
    files = rep["files"]
    assert files["overlay_1"].stat().st_size > 10_000
    assert files["frames"].read_text().count("\n") == 8
    assert files["mcap"].stat().st_size > 100_000  # images and the real point cloud
