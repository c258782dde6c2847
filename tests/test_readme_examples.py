"""The README's Python examples run as printed (the second on a real D435 frame)."""

import re
import shutil
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _python_blocks(section: str) -> list[str]:
    text = (ROOT / "README.md").read_text()
    body = text.split(f"## {section}\n", 1)[1].split("\n## ", 1)[0]
    return re.findall(r"```python\n(.*?)```", body, flags=re.S)


def test_python_examples_run_verbatim(sample_data, tmp_path, monkeypatch, capsys):
    blocks = _python_blocks("Python example")
    assert len(blocks) == 2
    rec = sample_data / "realsense-two-people-pointing"
    shutil.copy(rec / "camera.json", tmp_path / "camera.json")
    shutil.copy(rec / "color" / "00025.png", tmp_path / "rgb.png")
    shutil.copy(rec / "depth" / "00025.png", tmp_path / "depth.png")
    monkeypatch.chdir(tmp_path)
    for code in blocks:  # each on its own, as a user pastes it
        exec(compile(code, "README.md", "exec"), {})
    first, second = capsys.readouterr().out.strip().splitlines()
    assert first.startswith("[") and first.endswith("True")  # direction ... sign_resolved
    assert second.split()[0] in ("ok", "failed")
