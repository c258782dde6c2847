import json

from deixis.cli import main


def test_detect_skips_an_unreadable_image_of_several(sample_data, tmp_path, capsys):
    # three real D435 colour frames, the middle one truncated: the other two are detected and
    # drawn, the bad one is reported, and the exit status (2) says that one failed
    rec = sample_data / "realsense-two-people-pointing" / "color"
    a, b, c = tmp_path / "a.png", tmp_path / "b.png", tmp_path / "c.png"
    a.write_bytes((rec / "00020.png").read_bytes())
    b.write_bytes((rec / "00022.png").read_bytes()[:20000])
    c.write_bytes((rec / "00021.png").read_bytes())
    assert main(["detect", str(a), str(b), str(c), "--json", "--overlay", str(tmp_path / "ov")]) == 2
    cap = capsys.readouterr()
    rows = [json.loads(x) for x in cap.out.splitlines()]
    assert [r["image"] for r in rows] == [str(a), str(b), str(c)]
    assert rows[0]["people"] and rows[2]["people"] and "could not be decoded" in rows[1]["error"]
    assert sorted(p.name for p in (tmp_path / "ov").iterdir()) == ["a_overlay.png", "c_overlay.png"]
    assert "1 of 3 images could not be read; the first: colour image" in cap.err
    # one image alone: its error, as before
    assert main(["detect", str(b)]) == 2
    assert "could not be decoded" in capsys.readouterr().err
