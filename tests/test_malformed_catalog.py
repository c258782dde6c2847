"""The malformed-input catalog: every public entry point fed bad files and values.

Each case writes its bad input into a fresh folder, runs the command line, and checks that the
exit status is 2 (bad input; 1 for a failed write), that the message names what was expected or
where (file, line or key) on one line, that no traceback is printed, and that every file that
existed before the command is unchanged (hashed before and after). The second catalog (issue 13)
is in ``catalog_hardening.py``; a sample of the cases also runs through the installed console
script in a subprocess.
"""

from __future__ import annotations

import hashlib
import json
import os
import subprocess
import sys
from pathlib import Path

import cv2
import numpy as np
import pytest

from deixis.cli import main

from .catalog_hardening import CASES, SUBPROCESS_SAMPLE, release_locks

CAM = {"fx": 525.0, "fy": 525.0, "cx": 319.5, "cy": 239.5, "width": 64, "height": 48}


def _camera(d, content=None, name="cam.json"):
    p = d / name
    if isinstance(content, bytes):
        p.write_bytes(content)
    else:
        p.write_text(json.dumps(CAM) if content is None else content)
    return p


def _images(d, color_shape=(48, 64, 3), depth=None):
    cv2.imwrite(str(d / "c.png"), np.full(color_shape, 100, np.uint8))
    cv2.imwrite(str(d / "d.png"), np.full((48, 64), 1000, np.uint16) if depth is None else depth)
    return d / "c.png", d / "d.png"


def estimate_with(camera=None, color_shape=(48, 64, 3), depth=None, box="10,10,30,30", depth_file=None):
    def run(d):
        c, dd = _images(d, color_shape, depth)
        if depth_file is not None:
            dd = depth_file(d)
        cam = _camera(d, camera) if camera is None or isinstance(camera, str | bytes) else camera(d)
        return ["estimate", "--color", str(c), "--depth", str(dd), "--camera", str(cam), "--hand-box", box]
    return run


def _scene(text):
    def run(d):
        (d / "k.jsonl").write_text('{"t": 0, "people": []}\n')
        p = d / "s.yaml"
        if isinstance(text, bytes):
            p.write_bytes(text)
        else:
            p.write_text(text)
        return ["targets", "--keypoints", str(d / "k.jsonl"), "--scene", str(p), "--out", str(d / "o.jsonl")]
    return run


GOOD_SCENE = "planes:\n  - {name: wall, point: [4, 0, 0], normal: [-1, 0, 0]}\n"


def _keypoints(text):
    def run(d):
        (d / "s.yaml").write_text(GOOD_SCENE)
        p = d / "k.jsonl"
        if isinstance(text, bytes):
            p.write_bytes(text)
        else:
            p.write_text(text)
        return ["targets", "--keypoints", str(p), "--scene", str(d / "s.yaml"), "--out", str(d / "o.jsonl")]
    return run


def _isl(mutate):
    def run(d):
        from deixis.synth.dataset import write_synth_dataset

        write_synth_dataset(d / "ds", count=1, seed=3)
        mutate(d / "ds")
        return ["eval", str(d / "ds"), "--limit", "1", "--json", str(d / "r.json")]
    return run


def _folder(mutate):
    def run(d):
        f = d / "rec"
        (f / "color").mkdir(parents=True)
        (f / "depth").mkdir()
        cv2.imwrite(str(f / "color" / "a.png"), np.zeros((48, 64, 3), np.uint8))
        cv2.imwrite(str(f / "depth" / "a.png"), np.full((48, 64), 900, np.uint16))
        _camera(f, name="camera.json")
        mutate(f)
        return ["run", str(f), "--quiet", "--detector", "mediapipe"]
    return run


def _bag(content):
    def run(d):
        p = d / "x.bag"
        p.write_bytes(content)
        return ["run", str(p), "--quiet"]
    return run


def _config(text):
    def run(d):
        p = d / "c.yaml"
        p.write_text(text)
        return ["run", "synth", "--frames", "2", "--config", str(p), "--quiet"]
    return run


def _calib(text):
    def run(d):
        (d / "s.yaml").write_text(GOOD_SCENE)
        (d / "k.jsonl").write_text('{"t": 0, "people": []}\n')
        (d / "p.json").write_text(text)
        return ["targets", "--keypoints", str(d / "k.jsonl"), "--scene", str(d / "s.yaml"), "--calibration",
                str(d / "p.json"), "--out", str(d / "o.jsonl")]
    return run


def _onnx(content, gesture=True):
    def run(d):
        p = d / "m.onnx"
        if content is not None:
            p.write_bytes(content)
        img = d / "i.png"
        cv2.imwrite(str(img), np.zeros((48, 64, 3), np.uint8))
        if gesture:
            return ["detect", str(img), "--gesture", "cnn", "--gesture-model", str(p)]
        return ["detect", str(img), "--detector", "onnx", "--model", str(p)]
    return run


def _truncated_png(d):
    p = d / "t.png"
    ok, buf = cv2.imencode(".png", np.full((48, 64), 1000, np.uint16))
    p.write_bytes(buf.tobytes()[:60])
    return p


CATALOG = [
    # camera files
    ("camera: empty file", estimate_with(camera=""), "is empty"),
    ("camera: truncated JSON", estimate_with(camera='{"fx": 525.0, "fy"'), "not valid JSON"),
    ("camera: zero focal length", estimate_with(camera=json.dumps({**CAM, "fx": 0})), "fx must be a finite number > 0"),
    ("camera: negative focal length", estimate_with(camera=json.dumps({**CAM, "fy": -3})), "fy must be a finite number > 0"),
    ("camera: unknown key", estimate_with(camera=json.dumps({**CAM, "focal": 1})), "unknown key(s) ['focal']"),
    ("camera: missing key", estimate_with(camera=json.dumps({k: v for k, v in CAM.items() if k != "cy"})), "missing key(s) ['cy']"),
    ("camera: wrong type", estimate_with(camera=json.dumps({**CAM, "width": "wide"})), "width must be a whole number"),
    ("camera: NaN", estimate_with(camera='{"fx": NaN, "fy": 1, "cx": 1, "cy": 1, "width": 64, "height": 48}'), "fx must be a finite number"),
    ("camera: huge value", estimate_with(camera=json.dumps({**CAM, "width": 10**9})), "width must be a whole number in 1..100000"),
    ("camera: non-UTF-8", estimate_with(camera=b"\xff\xfe\x00"), "not UTF-8"),
    ("camera: a directory", estimate_with(camera=lambda d: d), "is a directory"),
    ("camera: missing path", estimate_with(camera=lambda d: d / "none.json"), "does not exist"),
    ("camera: bad depth encoding", estimate_with(camera=json.dumps({**CAM, "depth_encoding": "disparity"})), "depth_encoding must be one of"),
    ("camera: bad cam2world", estimate_with(camera=json.dumps({**CAM, "cam2world": [[1, 0], [0, 1]]})), "cam2world must have shape (4, 4)"),
    # colour and depth images
    ("depth: 8-bit PNG", estimate_with(depth=np.zeros((48, 64), np.uint8)), "is 8-bit"),
    ("depth: 3 channels", estimate_with(depth=np.zeros((48, 64, 3), np.uint16)), "must have one channel"),
    ("depth: truncated PNG", estimate_with(depth_file=_truncated_png), "could not be decoded"),
    ("depth: empty file", estimate_with(depth_file=lambda d: (d / "e.png").write_bytes(b"") or d / "e.png"), "empty"),
    ("depth: missing path", estimate_with(depth_file=lambda d: d / "nothing.png"), "does not exist"),
    ("images: sizes differ", estimate_with(color_shape=(40, 64, 3)), "same size"),
    ("box: empty", estimate_with(box="10,10,10,20"), "x1 > x0"),
    ("box: outside", estimate_with(box="100,100,120,120"), "outside the image"),
    ("box: not numbers", estimate_with(box="a,b,c,d"), "4 numbers"),
    # scene YAML
    ("scene: zero normal", _scene("planes:\n  - {name: w, point: [0, 0, 0], normal: [0, 0, 0]}\n"), "line 2"),
    ("scene: target off its plane", _scene(GOOD_SCENE + "targets:\n  - {id: A, plane: wall, center: [3, 0, 1]}\n"), "off its plane"),
    ("scene: duplicate ids", _scene("targets:\n  - {id: A, center: [0, 0, 1]}\n  - {id: A, center: [1, 0, 1]}\n"), "duplicate target id"),
    ("scene: unknown key", _scene("colour: red\n"), "unknown key(s)"),
    ("scene: non-UTF-8", _scene(b"planes: \xff\xfe\n"), "not UTF-8"),
    ("scene: empty", _scene(""), "must be a mapping"),
    ("scene: bad YAML", _scene("planes: [\n"), "not valid YAML"),
    ("scene: unknown plane", _scene("targets:\n  - {id: A, plane: roof, center: [0, 0, 1]}\n"), "plane 'roof' is not defined"),
    ("scene: size without plane", _scene("targets:\n  - {id: A, center: [0, 0, 1], size: [1, 1]}\n"), "needs its plane"),
    # skeleton JSON Lines
    ("skeletons: bad JSON", _keypoints("{nope\n"), "line 1: not valid JSON"),
    ("skeletons: unknown joint", _keypoints('{"t": 0, "people": [{"joints": {"tail": [0, 0, 0]}}]}\n'), "unknown joint 'tail'"),
    ("skeletons: out of order", _keypoints('{"t": 1, "people": []}\n{"t": 0, "people": []}\n'), "timestamps out of order"),
    ("skeletons: NaN joint", _keypoints('{"t": 0, "people": [{"joints": {"nose": [NaN, 0, 1]}}]}\n'), "must be finite"),
    ("skeletons: wrong type", _keypoints('{"t": "soon", "people": []}\n'), "'t' must be a finite number"),
    ("skeletons: missing people", _keypoints('{"t": 0}\n'), "expected an object with 't'"),
    ("skeletons: non-UTF-8", _keypoints(b'{"t": 0, "people": []}\n\xff\n'), "line 2: not UTF-8"),
    ("skeletons: huge value", _keypoints('{"t": 0, "people": [{"joints": {"nose": [1e9, 0, 1]}}]}\n'), "within +-10000 m"),
    # the seed's data-set folders
    ("isl: no annot folder", _isl(lambda ds: __import__("shutil").rmtree(ds / "annot")), "missing the annot/ folder"),
    ("isl: directory instead of folder", lambda d: ["eval", str(d / "nowhere")], "does not exist"),
    # image folders and sources
    ("folder: no camera", _folder(lambda f: (f / "camera.json").unlink()), "no camera.json"),
    ("folder: timestamps out of order", _folder(lambda f: (
        cv2.imwrite(str(f / "color" / "b.png"), np.zeros((48, 64, 3), np.uint8)),
        cv2.imwrite(str(f / "depth" / "b.png"), np.zeros((48, 64), np.uint16)),
        (f / "timestamps.txt").write_text("a 2.0\nb 1.0\n"))), "out of order"),
    ("folder: nothing paired", _folder(lambda f: (f / "depth" / "a.png").rename(f / "depth" / "z.png")), "matching names"),
    ("source: path does not exist", lambda d: ["run", str(d / "gone")], "no such file or folder"),
    # bags
    ("bag: 0 bytes", _bag(b""), "bag"),
    ("bag: not a bag", _bag(b"this is not a bag at all\n" * 10), "bag"),
    # pipeline config
    ("config: unknown key", _config("ray_model: fused\n"), "unknown key 'ray_model'"),
    ("config: bad ray model", _config("ray_models: [laser]\n"), "ray_models must be"),
    ("config: bad type", _config("max_gap: lots\n"), "max_gap must be a whole number"),
    ("config: bad YAML", _config("ray_models: [\n"), "not valid YAML"),
    # calibration profiles
    ("calibration: bad model", _calib('{"users": {"a": {"planes": {"wall": {"model": "cubic"}}}}}'), "model must be one of"),
    ("calibration: bad coefficients", _calib('{"users": {"a": {"planes": {"wall": {"model": "per_axis", "coef": [1]}}}}}'), "coef must be"),
    ("calibration: not JSON", _calib("users: yes"), "not valid JSON"),
    # ONNX models
    ("onnx: missing gesture model", _onnx(None), "does not exist"),
    ("onnx: not a model", _onnx(b"\x08\x01garbage"), "not a loadable ONNX model"),
    ("onnx: detector not a model", _onnx(b"junk", gesture=False), "not a loadable ONNX model"),
    # the other commands
    ("calibrate: no true targets", lambda d: (
        (d / "s.yaml").write_text(GOOD_SCENE), (d / "k.jsonl").write_text('{"t": 0, "people": []}\n'),
        ["calibrate", "--keypoints", str(d / "k.jsonl"), "--scene", str(d / "s.yaml"), "--out", str(d / "p.json")])[-1],
     "no calibration could be fitted"),
    ("experiment: bad iterations", lambda d: ["experiment", "e1", "--iterations", "0"], "--iterations must be >= 1"),
    ("experiment: unknown ray model", lambda d: ["experiment", "e2", "--models", "laser", "--iterations", "1"],
     "unknown ray model"),
    ("batch: input does not exist", lambda d: ["batch", str(d / "nothing"), "--out", str(d / "o")], "does not exist"),
    ("run: resume without events", lambda d: ["run", "synth", "--resume"], "--resume needs the --events file"),
    ("targets: hand model on skeletons", lambda d: (
        (d / "s.yaml").write_text(GOOD_SCENE), (d / "k.jsonl").write_text('{"t": 0, "people": []}\n'),
        ["targets", "--keypoints", str(d / "k.jsonl"), "--scene", str(d / "s.yaml"), "--out", str(d / "o.jsonl"),
         "--ray-model", "fused"])[-1], "invalid choice"),
    # arguments
    ("demo: zero frames", lambda d: ["demo", "--out", str(d), "--frames", "0"], "--frames must be >= 1"),
    ("synth: zero count", lambda d: ["synth", str(d / "o"), "--count", "0"], "--count must be >= 1"),
    ("train: bad epochs", lambda d: ["train-gesture", str(d), "--epochs", "0", "--out", str(d / "g.onnx")], "--epochs must be >= 1"),
]


CATALOG = [(*c, 2) for c in CATALOG] + CASES


def _hashes(root: Path) -> dict[str, str]:
    out = {}
    for dirpath, _, files in os.walk(root):
        for f in files:
            p = Path(dirpath) / f
            if p.is_file() and not p.is_symlink():
                out[str(p)] = hashlib.sha256(p.read_bytes()).hexdigest()
    return out


def _check(name: str, rc: int, code: int, err: str, expect: str, before: dict[str, str], root: Path) -> None:
    lines = [ln for ln in err.splitlines() if ln.strip() and not ln.startswith(("W0000", "I0000", "WARNING: All log"))]
    assert rc == code, f"{name}: exit {rc}, stderr: {err[-2000:]}"
    assert expect in err, f"{name}: {err[-2000:]}"
    assert "Traceback" not in err, f"{name}: {err[-2000:]}"
    msg = [ln for ln in lines if ln.startswith("deixis")]
    assert msg and len(msg[-1]) <= 700, f"{name}: the message is missing or longer than 700 characters: {err[-800:]}"
    after = _hashes(root)
    changed = [p for p, h in before.items() if after.get(p) != h]
    assert not changed, f"{name}: input files changed or removed: {changed}"


@pytest.mark.parametrize(("name", "make", "expect", "code"), CATALOG, ids=[c[0] for c in CATALOG])
def test_malformed_input_gets_a_clean_error(tmp_path, capsys, name, make, expect, code):
    try:
        args = make(tmp_path)
        before = _hashes(tmp_path)
        rc = main(args)
    finally:
        release_locks()
    err = capsys.readouterr().err
    _check(name, rc, code, err, expect, before, tmp_path)


SAMPLE = [c for c in CATALOG if c[0] in SUBPROCESS_SAMPLE]


@pytest.mark.parametrize(("name", "make", "expect", "code"), SAMPLE, ids=[c[0] for c in SAMPLE])
def test_through_the_console_script(tmp_path, name, make, expect, code):
    script = Path(sys.executable).with_name("deixis")
    if not script.is_file():
        pytest.skip(f"the deixis console script is not installed beside {sys.executable}")
    try:
        args = make(tmp_path)
        before = _hashes(tmp_path)
        src = str(Path(__file__).resolve().parents[1] / "src")
        env = {**os.environ, "PYTHONPATH": src + os.pathsep + os.environ.get("PYTHONPATH", "")}
        proc = subprocess.run([str(script), *args], capture_output=True, text=True, timeout=120, env=env)
    finally:
        release_locks()
    _check(name, proc.returncode, code, proc.stderr, expect, before, tmp_path)


def test_the_catalog_is_large_enough():
    assert len(CATALOG) >= 150 and len(SAMPLE) == len(SUBPROCESS_SAMPLE)
