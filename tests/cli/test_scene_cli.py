import pytest
import yaml

from deixis.cli import main


@pytest.mark.parametrize(
    ("extra", "match"),
    [
        (["--min-share", "-1"], "--min-share must be a share of the points in (0, 1), got -1.0"),
        (["--min-share", "2"], "--min-share must be a share of the points in (0, 1), got 2.0"),
        (["--tol", "0"], "--tol must be in (0, 1) metres"),
        (["--panels", "3by2"], "--panels: expected COLSxROWS such as 3x2"),
        (["--max-planes", "0"], "--max-planes must be at least 1"),
    ],
)
def test_bad_options(sample_data, tmp_path, capsys, extra, match):
    src = sample_data / "realsense-two-people-pointing"
    assert main(["scene", "fit", str(src), "--out", str(tmp_path / "s.yaml"), *extra]) == 2
    assert match in capsys.readouterr().err
    assert not (tmp_path / "s.yaml").exists()


def test_fit_real_room_with_panels(sample_data, tmp_path, capsys):
    src = sample_data / "realsense-two-people-pointing"
    out = tmp_path / "s.yaml"
    assert main(["scene", "fit", str(src), "--out", str(out), "--frames", "10", "--panels", "3x2"]) == 0
    data = yaml.safe_load(out.read_text())
    assert data["planes"][0]["name"] == "wall" and len(data["targets"]) == 6
    assert {t["plane"] for t in data["targets"]} == {"wall"}
    assert "6 targets; 10 frames, 0 skipped" in capsys.readouterr().out


def test_furniture_and_slanted_planes_are_left_out_unless_asked(sample_data, tmp_path, capsys):
    # the real room: RANSAC also finds a plane 0.7 m in front of the back wall (the sofa and the
    # seated man, who stay put) and a slanted one; in a scene they caught 11 of 67 fused rays
    src = sample_data / "realsense-two-people-pointing"
    assert main(["scene", "fit", str(src), "--out", str(tmp_path / "room.yaml")]) == 0
    out = capsys.readouterr().out
    assert [p["name"] for p in yaml.safe_load((tmp_path / "room.yaml").read_text())["planes"]] == ["wall", "wall_2"]
    assert "left out wall_3: parallel to wall and 0.70 m in front of it" in out
    assert "left out plane: neither floor, ceiling nor wall" in out
    assert main(["scene", "fit", str(src), "--out", str(tmp_path / "all.yaml"), "--all-planes"]) == 0
    names = [p["name"] for p in yaml.safe_load((tmp_path / "all.yaml").read_text())["planes"]]
    assert names == ["wall", "wall_2", "plane", "wall_3"]


def test_a_data_set_of_stills_is_fitted_on_its_first_sample(tmp_path, capsys):
    # the seed layout holds unrelated scenes: a per-pixel median over them is no room
    assert main(["synth", str(tmp_path / "set"), "--count", "3", "--seed", "5"]) == 0
    capsys.readouterr()
    assert main(["scene", "fit", str(tmp_path / "set"), "--out", str(tmp_path / "s.yaml"), "--all-planes"]) == 0
    out = capsys.readouterr().out
    assert "holds unrelated stills: the planes are fitted to its first sample only" in out
    assert "; 1 frames, 0 skipped" in out
