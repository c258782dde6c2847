"""The second malformed-input catalog (issue 13): outputs over inputs, YAML/JSON bombs, huge
numbers, header bombs, resume mix-ups, write failures, typos and range checks.

Each case is ``(name, make, expect, code)``: ``make(tmp)`` writes its input and returns the
arguments; the command must exit ``code`` (2 bad input, 1 write failure) with ``expect`` in a
one-line message, no traceback, and every file that existed before unchanged.
"""

from __future__ import annotations

import fcntl
import json
import os
import struct
import zlib

import cv2
import numpy as np

CAM = {"fx": 525.0, "fy": 525.0, "cx": 31.5, "cy": 23.5, "width": 64, "height": 48}
SCENE = "planes:\n  - {name: wall, point: [4, 0, 0], normal: [-1, 0, 0]}\n"
BOMB = "a: &a [x, x, x, x, x, x, x, x, x]\n" + "".join(
    f"{c}: &{c} [*{p}, *{p}, *{p}, *{p}, *{p}, *{p}, *{p}, *{p}, *{p}]\n"
    for p, c in zip("abcdefgh", "bcdefghi", strict=True))
DEEP_JSON = "[" * 100_000 + "]" * 100_000
DEEP_YAML = "[" * 100_000 + "]" * 100_000 + "\n"
HUGE = "9" * 400
_HELD: list[int] = []  # lock file descriptors held by cases (released by the test)


def png_header(w: int, h: int) -> bytes:
    """A tiny PNG whose header claims w x h pixels (a header bomb)."""
    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))
    ihdr = struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", zlib.compress(b"\0" * 64)) + chunk(b"IEND", b"")


def jpeg_header(w: int, h: int) -> bytes:
    ok, buf = cv2.imencode(".jpg", np.zeros((8, 8, 3), np.uint8))
    b = bytearray(buf.tobytes())
    i = b.index(b"\xff\xc0")
    b[i + 5:i + 9] = struct.pack(">HH", h, w)
    return bytes(b)


def folder(d, frames=1, camera=None):
    f = d / "rec"
    (f / "color").mkdir(parents=True)
    (f / "depth").mkdir()
    for i in range(frames):
        cv2.imwrite(str(f / "color" / f"f{i}.png"), np.zeros((48, 64, 3), np.uint8))
        cv2.imwrite(str(f / "depth" / f"f{i}.png"), np.full((48, 64), 900, np.uint16))
    (f / "camera.json").write_text(json.dumps(CAM if camera is None else camera))
    return f


def run_folder(mutate=None, extra=(), frames=1):
    def make(d):
        f = folder(d, frames)
        if mutate is not None:
            mutate(f, d)
        return ["run", str(f), "--quiet", "--detector", "truth", *[a.format(d=d, f=f) for a in extra]]
    return make


def run_synth(*extra, config=None):
    def make(d):
        args = ["run", "synth", "--frames", "2", "--quiet"]
        if config is not None:
            (d / "c.yaml").write_text(config)
            args += ["--config", str(d / "c.yaml")]
        return args + [a.format(d=d) for a in extra]
    return make


def estimate(camera=None, color=None, depth=None, extra=()):
    def make(d):
        cv2.imwrite(str(d / "c.png"), np.full((48, 64, 3), 100, np.uint8))
        cv2.imwrite(str(d / "d.png"), np.full((48, 64), 1000, np.uint16))
        if color is not None:
            (d / "c.png").write_bytes(color)
        if depth is not None:
            name, data = depth
            (d / name).write_bytes(data) if isinstance(data, bytes) else np.save(d / name, data)
        cam = d / "cam.json"
        cam.write_text(camera if isinstance(camera, str) else json.dumps(camera or CAM))
        dname = depth[0] if depth is not None else "d.png"
        return ["estimate", "--color", str(d / "c.png"), "--depth", str(d / dname), "--camera", str(cam),
                "--hand-box", "10,10,30,30", *[a.format(d=d) for a in extra]]
    return make


def targets(scene=SCENE, keypoints='{"t": 0, "people": []}\n', out="o.jsonl", extra=(), scene_name="s.yaml"):
    def make(d):
        (d / scene_name).write_text(scene)
        (d / "k.jsonl").write_text(keypoints)
        return ["targets", "--keypoints", str(d / "k.jsonl"), "--scene", str(d / scene_name), "--out",
                str(d / out), *[a.format(d=d) for a in extra]]
    return make


def camera_file(text, name="cam.json"):
    def make(d):
        (d / name).write_text(text)
        cv2.imwrite(str(d / "c.png"), np.full((48, 64, 3), 100, np.uint8))
        cv2.imwrite(str(d / "d.png"), np.full((48, 64), 1000, np.uint16))
        return ["estimate", "--color", str(d / "c.png"), "--depth", str(d / "d.png"), "--camera", str(d / name),
                "--hand-box", "10,10,30,30"]
    return make


def eval_dir(*extra, annot=("img0.txt",)):
    def make(d):
        (d / "ds" / "annot").mkdir(parents=True)
        for n in annot:
            (d / "ds" / "annot" / n).write_text("0 0 1\n1 0 0\n1 1 5 5\n")
        return ["eval", str(d / "ds"), *[a.format(d=d) for a in extra]]
    return make


def batch(*extra, prepare=None):
    def make(d):
        f = folder(d)
        if prepare is not None:
            prepare(d, f)
        return ["batch", str(f), *[a.format(d=d, f=f) for a in extra]]
    return make


def detect(*extra, images=("a.png",)):
    def make(d):
        for name in images:
            (d / name).parent.mkdir(parents=True, exist_ok=True)
            cv2.imwrite(str(d / name), np.zeros((48, 64, 3), np.uint8))
        return ["detect", *[str(d / n) for n in images], *[a.format(d=d) for a in extra]]
    return make


def resume_with(first_line=None, text=None, lock=False, same_source_other_config=False):
    def make(d):
        f = folder(d, 3)
        ev = d / "ev.jsonl"
        if same_source_other_config:
            from deixis.outputs.resume import log_header
            from deixis.pipeline import PipelineConfig
            from deixis.sources.files import ImageFolderSource

            hdr = log_header(str(f), ImageFolderSource(f), PipelineConfig(max_gap=7))
            ev.write_text(json.dumps(hdr) + "\n")
        elif text is not None:
            ev.write_text(text)
        else:
            ev.write_text(json.dumps(first_line) + "\n")
        if lock:
            fd = os.open(ev, os.O_RDONLY)
            fcntl.flock(fd, fcntl.LOCK_EX)
            _HELD.append(fd)
        return ["run", str(f), "--quiet", "--detector", "truth", "--events", str(ev), "--resume"]
    return make


def bag_dir(d):
    b = d / "bag"
    b.mkdir()
    (b / "metadata.yaml").write_text("rosbag2_bagfile_information: {version: 9}\n")
    (b / "bag_0.mcap").write_bytes(b"\x89MCAP0\r\n" + b"\0" * 584)
    return b


def symlink_camera(f, d):
    (d / "outside.json").write_text(json.dumps(CAM))
    (f / "camera.json").unlink()
    (f / "camera.json").symlink_to(d / "outside.json")


def two_stems(d):
    (d / "x").mkdir()
    (d / "y").mkdir()
    for p in ("x/a.png", "y/a.png"):
        cv2.imwrite(str(d / p), np.zeros((48, 64, 3), np.uint8))


def landmark_csv(d):
    rows = "\n".join("2," + ",".join(["0.5"] * 42) for _ in range(20))
    (d / "k.csv").write_text(rows + "\n")
    return ["train-gesture", str(d / "k.csv"), "--model", "landmarks", "--out", str(d / "m.json")]


CASES = [
    # outputs that are, contain or lie inside an input (checked before anything is touched)
    ("overlap: --ros-out is the input bag", lambda d: ["run", str(bag_dir(d)), "--ros-out", str(d / "bag"),
                                                       "--overwrite", "--quiet"], "is the input SOURCE", 2),
    ("overlap: --ros-out contains the input", lambda d: ["run", str(bag_dir(d)), "--ros-out", str(d), "--overwrite",
                                                         "--quiet"], "contains the input", 2),
    ("overlap: --overlay inside the folder", run_folder(extra=("--overlay", "{f}/color/ov")), "lies inside the input", 2),
    ("overlap: --events is the camera", run_folder(lambda f, d: (d / "cam.json").write_text(json.dumps(CAM)), extra=(
        "--events", "{d}/cam.json", "--camera", "{d}/cam.json", "--overwrite")), "is the input --camera", 2),
    ("overlap: --record equals --events", run_synth("--events", "{d}/e.x", "--record", "{d}/e.x"), "are the same path", 2),
    ("overlap: targets --out is --keypoints", targets(out="k.jsonl", extra=("--overwrite",)), "is the input --keypoints", 2),
    ("overlap: targets --out is --scene", targets(out="s.yaml", extra=("--overwrite",)), "is the input --scene", 2),
    ("overlap: calibrate --out is --keypoints", lambda d: (
        (d / "s.yaml").write_text(SCENE), (d / "k.jsonl").write_text('{"t": 0, "people": []}\n'),
        ["calibrate", "--keypoints", str(d / "k.jsonl"), "--scene", str(d / "s.yaml"), "--out", str(d / "k.jsonl"),
         "--overwrite"])[-1], "is the input --keypoints", 2),
    ("overlap: batch --out is the input", batch("--out", "{f}", "--overwrite"), "is the input", 2),
    ("overlap: batch --out inside the input", batch("--out", "{f}/results"), "lies inside the input", 2),
    ("overlap: eval --json inside the data set", eval_dir("--json", "{d}/ds/r.json"), "lies inside the input DIR", 2),
    ("overlap: estimate --overlay is --color", estimate(extra=("--overlay", "{d}/c.png", "--overwrite")),
     "is the input --color", 2),
    ("overlap: detect --overlay is the image", detect("--overlay", "{d}/a.png", "--overwrite"), "is the input image", 2),
    ("overlap: train --out is the data", lambda d: ((d / "k.csv").write_text("2,1\n"),
                                                    ["train-gesture", str(d / "k.csv"), "--model", "landmarks", "--out",
                                                     str(d / "k.csv"), "--overwrite"])[-1], "is the input DATA", 2),
    # YAML alias bombs and deep nesting
    ("bomb: scene aliases", targets(scene=BOMB), "alias", 2),
    ("bomb: config detector_options aliases", run_synth(config="detector_options:\n" + "".join(
        "  " + ln + "\n" for ln in BOMB.splitlines())), "alias", 2),
    ("bomb: camera name aliases", camera_file(BOMB + "name: *i\n", "cam.yaml"), "alias", 2),
    ("deep: scene YAML 1e5 levels", targets(scene=DEEP_YAML), "nested deeper than 64", 2),
    ("deep: camera JSON 1e5 levels", camera_file(DEEP_JSON), "nested deeper than 64", 2),
    ("deep: config YAML 1e5 levels", run_synth(config="detector_options: " + DEEP_YAML), "nested deeper than 64", 2),
    ("deep: skeleton line 1e5 levels", targets(keypoints=DEEP_JSON + "\n"), "line 1: JSON nested deeper", 2),
    ("deep: calibration JSON", lambda d: ((d / "s.yaml").write_text(SCENE), (d / "k.jsonl").write_text(
        '{"t": 0, "people": []}\n'), (d / "p.json").write_text(DEEP_JSON), [
        "targets", "--keypoints", str(d / "k.jsonl"), "--scene", str(d / "s.yaml"), "--calibration", str(d / "p.json"),
        "--out", str(d / "o.jsonl")])[-1], "nested deeper than 64", 2),
    ("deep: 65 levels is one too many", camera_file("[" * 65 + "]" * 65), "nested deeper than 64", 2),
    # huge numbers (OverflowError) and values in messages
    ("huge: camera fx 400 digits", camera_file(json.dumps(CAM).replace("525.0", HUGE, 1)), "400-digit integer", 2),
    ("huge: camera width 400 digits", camera_file(json.dumps({**CAM, "width": 10**400})), "width must be a whole number", 2),
    ("huge: skeleton timestamp 400 digits", targets(keypoints='{"t": ' + HUGE + ', "people": []}\n'), "'t' must be a finite", 2),
    ("huge: skeleton joint 400 digits", targets(keypoints='{"t": 0, "people": [{"joints": {"nose": [' + HUGE
                                               + ', 0, 1]}}]}\n'), "must be finite metres", 2),
    ("huge: scene center 400 digits", targets(scene=SCENE + "targets:\n  - {id: A, center: [" + HUGE + ", 0, 0]}\n"),
     "center must be", 2),
    ("huge: scene center 1e7 m", targets(scene=SCENE + "targets:\n  - {id: A, center: [1.0e+7, 0, 0]}\n"), "within +-1e+06 m", 2),
    ("huge: a 100 kB id is cut in the message", targets(scene="targets:\n" + ("  - {id: " + "k" * 100_000
                                                                               + ", center: [0, 0, 1]}\n") * 2),
     "duplicate target id 'kkkk", 2),
    ("range: camera fx 1e-200", camera_file(json.dumps({**CAM, "fx": 1e-200, "fy": 1e-200})), "focal length in 1..1e+06", 2),
    ("range: camera cx 1e300", camera_file(json.dumps({**CAM, "cx": 1e300})), "cx must be within", 2),
    ("range: camera fy 1e9", camera_file(json.dumps({**CAM, "fy": 1e9})), "fy must be a focal length", 2),
    # image headers read before decoding, dtypes, files versus folders
    ("header: depth PNG claims 1e5 x 1e5", estimate(depth=("bomb.png", png_header(100_000, 100_000))),
     "header claims 100000 x 100000", 2),
    ("header: colour PNG claims 20000^2", estimate(color=png_header(20_000, 20_000)), "more than the cap", 2),
    ("header: colour JPEG claims 30000^2", lambda d: (estimate()(d), (d / "j.jpg").write_bytes(jpeg_header(30_000, 30_000)),
                                                      ["estimate", "--color", str(d / "j.jpg"), "--depth", str(d / "d.png"),
                                                       "--camera", str(d / "cam.json"), "--hand-box", "1,1,5,5"])[-1],
     "header claims 30000 x 30000", 2),
    ("header: --max-pixels 100 refuses 64x48", lambda d: [*estimate()(d), "--max-pixels", "100"], "cap of 100", 2),
    ("header: --max-pixels 0", lambda d: ["--max-pixels", "0", "synth", str(d / "o")], "--max-pixels must be >= 1", 2),
    ("header: PNG claims 0 x 5", estimate(depth=("z.png", png_header(0, 5))), "claims 0 x 5", 2),
    ("depth: complex .npy", estimate(depth=("c.npy", np.zeros((48, 64), np.complex64))), "dtype complex64", 2),
    ("depth: float16 .npy", estimate(depth=("h.npy", np.zeros((48, 64), np.float16))), "dtype float16", 2),
    ("depth: .npy of objects", estimate(depth=("o.npy", np.array([{"a": 1}], dtype=object))), "not a plain numpy array", 2),
    ("depth: .npy of 3 dims", estimate(depth=("t.npy", np.zeros((2, 48, 64), np.float32))), "must be (H, W)", 2),
    ("depth: a folder", lambda d: [*estimate()(d)[:4], str(d), *estimate()(d)[5:]], "is a directory", 2),
    ("camera: a path with a newline", lambda d: [*estimate()(d)[:6], str(d / "new\nline.json"), *estimate()(d)[7:]],
     "does not exist", 2),
    ("skeletons: --keypoints is a folder", lambda d: ((d / "sub").mkdir(), [*targets()(d)[:2], str(d / "sub"),
                                                                            *targets()(d)[3:]])[-1], "is a directory", 2),
    ("scene: a folder", lambda d: ((d / "sub").mkdir(), [*targets()(d)[:4], str(d / "sub"), *targets()(d)[5:]])[-1],
     "is a directory", 2),
    # scene types and structure
    ("scene: planes not a list", targets(scene="planes: {name: w}\n"), "'planes' must be a list", 2),
    ("scene: target id a list", targets(scene="targets:\n  - {id: [1, 2], center: [0, 0, 1]}\n"), "id must be a string", 2),
    ("scene: plane name a list", targets(scene="planes:\n  - {name: [w], point: [0, 0, 0], normal: [1, 0, 0]}\n"),
     "name must be a non-empty string", 2),
    ("scene: target plane a list", targets(scene=SCENE + "targets:\n  - {id: A, plane: [wall], center: [4, 0, 0]}\n"),
     "is not defined", 2),
    ("scene: center of booleans", targets(scene="targets:\n  - {id: A, center: [true, false, true]}\n"), "3 numbers", 2),
    ("scene: duplicate plane", targets(scene=SCENE + "  - {name: wall, point: [0, 0, 0], normal: [0, 0, 1]}\n"),
     "duplicate plane name", 2),
    # pipeline configuration checked at load
    ("config: smoothing a string", run_synth(config="smoothing: fast\n"), "smoothing must be", 2),
    ("config: smoothing beta a string", run_synth(config="smoothing: {beta: high}\n"), "smoothing.beta must be", 2),
    ("config: max_elbow_angle_deg a string", run_synth(config="max_elbow_angle_deg: wide\n"), "max_elbow_angle_deg must be", 2),
    ("config: max_elbow_angle_deg 500", run_synth(config="max_elbow_angle_deg: 500\n"), "(0, 180]", 2),
    ("config: ray_models nested list", run_synth(config="ray_models: [[fused]]\n"), "ray_models must be", 2),
    ("config: detector_options a list", run_synth(config="detector_options: [1]\n"), "detector_options must be", 2),
    ("config: method a number", run_synth(config="method: 3\n"), "method must be a string", 2),
    ("config: heartbeat_every 0", run_synth(config="heartbeat_every: 0\n"), "heartbeat_every must be", 2),
    # run options
    ("run: --frames -5", run_synth("--frames", "-5"), "--frames must be >= 1", 2),
    ("run: --frames 0 on a folder", run_folder(extra=("--frames", "0")), "--frames must be >= 1", 2),
    ("run: --fsync-interval nan", run_synth("--fsync-interval", "nan"), "--fsync-interval must be", 2),
    ("run: --fsync-interval -1", run_synth("--fsync-interval", "-1"), "--fsync-interval must be", 2),
    ("run: --port 0", run_synth("--port", "0"), "--port must be in 1..65535", 2),
    ("run: --port 70000", run_synth("--port", "70000"), "--port must be in 1..65535", 2),
    ("run: --events exists", lambda d: ((d / "e.jsonl").write_text("mine\n"), run_synth("--events", "{d}/e.jsonl")(d))[-1],
     "exists; pass --overwrite", 2),
    ("run: --events is a folder", run_synth("--events", "{d}", "--overwrite"), "is a directory", 2),
    ("run: --overlay is a file", lambda d: ((d / "o.png").write_text("x"), run_synth("--overlay", "{d}/o.png")(d))[-1],
     "is a file; expected a folder", 2),
    ("run: symlinked camera.json", run_folder(symlink_camera), "symbolic link", 2),
    ("run: non-finite timestamp", run_folder(lambda f, d: (f / "timestamps.txt").write_text("f0 nan\n")),
     "timestamp must be a finite", 2),
    ("run: infinite timestamp", run_folder(lambda f, d: (f / "timestamps.txt").write_text("f0 inf\n")),
     "timestamp must be a finite", 2),
    ("run: image folder is a file", lambda d: ((d / "x.txt").write_text("x"), ["run", str(d / "x.txt"), "--quiet"])[-1],
     "expected an image folder", 2),
    ("run: -v after the command", lambda d: ["run", "synth", "--frames", "-1", "-v"], "--frames must be", 2),
    # resume: the log must be ours, from this source and this configuration, and not in use
    ("resume: an unrelated text file", resume_with(text="my notes\nno newline at the end"), "not a deixis event-log header", 2),
    ("resume: an empty file", resume_with(text=""), "not a deixis event-log header", 2),
    ("resume: a log of another source", resume_with({"event": "log_started", "source": {"spec": "/elsewhere"},
                                                     "config_sha256": "0"}), "written from another source", 2),
    ("resume: another configuration", resume_with(same_source_other_config=True), "another pipeline configuration", 2),
    ("resume: the log is locked by another run", resume_with(text='{"event": "log_started"}\n', lock=True),
     "in use by another deixis run", 2),
    ("resume: a live camera", lambda d: ((d / "e.jsonl").write_text("{}\n"),
                                         ["run", "realsense", "--events", str(d / "e.jsonl"), "--resume"])[-1],
     "finite sources", 2),
    # write failures stop the run with exit 1 and say what was lost
    ("write: --events to /dev/full", run_synth("--events", "/dev/full", "--overwrite"), "events from the header on are lost", 1),
    # batch
    ("batch: --retries -1", batch("--out", "{d}/o", "--retries", "-1"), "--retries must be >= 0", 2),
    ("batch: --workers 0", batch("--out", "{d}/o", "--workers", "0"), "--workers must be >= 1", 2),
    ("batch: --out is a file", batch("--out", "{d}/o.txt", prepare=lambda d, f: (d / "o.txt").write_text("x")),
     "is a file", 2),
    ("batch: a finished batch is not replaced", batch("--out", "{d}/o", prepare=lambda d, f: (
        (d / "o").mkdir(), (d / "o" / "episodes.jsonl").write_text("{}\n"),
        (d / "o" / "summary.json").write_text('{"complete": true, "failed": 0}'))), "a finished batch", 2),
    ("batch: a bad --scene", batch("--out", "{d}/o", "--scene", "{d}/s.yaml", prepare=lambda d, f: (
        d / "s.yaml").write_text("colour: red\n")), "unknown key(s)", 2),
    ("batch: a bad --config", batch("--out", "{d}/o", "--config", "{d}/c.yaml", prepare=lambda d, f: (
        d / "c.yaml").write_text("smoothing: fast\n")), "smoothing must be", 2),
    # eval: typos and ranges before any sample runs
    ("eval: --method plane-sweep", eval_dir("--method", "plane-sweep"), "unknown direction method 'plane-sweep'", 2),
    ("eval: --param foo=3", eval_dir("--param", "foo=3"), "has no parameter 'foo'; its parameters:", 2),
    ("eval: --param n2=3 under the default", eval_dir("--param", "n2=3"), "has no parameter 'n2'", 2),
    ("eval: --param n2=3 under distal_line", eval_dir("--method", "distal_line", "--param", "n2=3"),
     "'distal_line' has no parameter 'n2'", 2),
    ("eval: --param eps2 under pca", eval_dir("--method", "pca", "--param", "eps2=1"), "'pca' has no parameter 'eps2'", 2),
    ("eval: --param without =", eval_dir("--param", "n2"), "KEY=VALUE", 2),
    ("eval: --limit -1", eval_dir("--limit", "-1"), "--limit must be >= 1", 2),
    ("eval: --limit 0", eval_dir("--limit", "0"), "--limit must be >= 1", 2),
    ("eval: --workers 0", eval_dir("--workers", "0"), "--workers must be >= 1", 2),
    ("eval: unwritable --json", lambda d: ((d / "f").write_text("x"), eval_dir("--json", "{d}/f/r.json")(d))[-1],
     "cannot be written", 2),
    ("eval: --json is a folder", eval_dir("--json", "{d}", "--overwrite"), "is a directory", 2),
    ("eval: img0 and img00", eval_dir(annot=("img0.txt", "img00.txt")), "are both sample 0", 2),
    # estimate, detect
    ("estimate: --method typo", estimate(extra=("--method", "distal-line")), "unknown direction method", 2),
    ("estimate: --overlay x.txt", estimate(extra=("--overlay", "{d}/x.txt")), "must be an image file name", 2),
    ("estimate: --overlay a folder", lambda d: ((d / "sub").mkdir(), estimate(extra=("--overlay", "{d}/sub"))(d))[-1],
     "must be an image file name", 2),
    ("detect: --overlay x.txt", detect("--overlay", "{d}/x.txt"), "must be an image file", 2),
    ("detect: two images of one name", lambda d: (two_stems(d), ["detect", str(d / "x/a.png"), str(d / "y/a.png"),
                                                                 "--overlay", str(d / "ov")])[-1], "same file name", 2),
    ("detect: overlay exists", lambda d: (detect()(d), (d / "ov").mkdir(), (d / "ov" / "a_overlay.png").write_bytes(b"m"),
                                          ["detect", str(d / "a.png"), str(d / "a.png"), "--overlay", str(d / "ov")])[-1],
     "exists; pass --overwrite", 2),
    ("detect: several images, --overlay a file", lambda d: ((d / "o.png").write_text("x"), detect(
        "--overlay", "{d}/o.png", images=("a.png", "b.png"))(d))[-1], "must be a folder", 2),
    # targets, calibrate, experiment, synth, train, demo
    ("targets: --max-elbow-angle 500", targets(extra=("--max-elbow-angle", "500")), "must be in (0, 180]", 2),
    ("targets: --out a folder", lambda d: ((d / "sub").mkdir(), [*targets()(d)[:-1], str(d / "sub")])[-1],
     "is a directory", 2),
    ("experiment: unwritable --json", lambda d: ((d / "f").write_text("x"), ["experiment", "e1", "--json",
                                                                             str(d / "f" / "r.json")])[-1],
     "cannot be written", 2),
    ("experiment: --json exists", lambda d: ((d / "r.json").write_text("{}"), ["experiment", "e1", "--json",
                                                                               str(d / "r.json")])[-1], "exists", 2),
    ("synth: --count 1e8", lambda d: ["synth", str(d / "o"), "--count", str(10**8)], "more than 100,000 samples", 2),
    ("synth: out is a file", lambda d: ((d / "o").write_text("x"), ["synth", str(d / "o")])[-1], "is not a folder", 2),
    ("train: one-class landmark CSV", landmark_csv, "needs two classes", 2),
    ("train: --patience 0", lambda d: ["train-gesture", str(d), "--patience", "0", "--out", str(d / "g.onnx")],
     "--patience must be >= 1", 2),
    ("demo: --out holds a user's file", lambda d: ((d / "events.jsonl").write_text("mine\n"),
                                                   ["demo", "--out", str(d)])[-1], "not from a demo run", 2),
    ("demo: --out is a file", lambda d: ((d / "f").write_text("x"), ["demo", "--out", str(d / "f")])[-1],
     "is a file; expected a folder", 2),
]

#: a sample that also runs through the real console script (a subprocess), so "no traceback"
#: covers interpreter start-up and the entry point too
SUBPROCESS_SAMPLE = ["overlap: --ros-out is the input bag", "bomb: scene aliases", "deep: camera JSON 1e5 levels",
                     "huge: skeleton timestamp 400 digits", "header: depth PNG claims 1e5 x 1e5",
                     "resume: an unrelated text file", "write: --events to /dev/full", "eval: --param foo=3",
                     "estimate: --overlay x.txt", "run: -v after the command"]


def release_locks() -> None:
    while _HELD:
        os.close(_HELD.pop())

CASES += [
    ("skeletons: person id a list", targets(keypoints='{"t": 0, "people": [{"joints": {"nose": [0, 0, 1]}, "id": [1]}]}\n'),
     "id must be a string or a whole number", 2),
    ("skeletons: target a mapping", targets(keypoints='{"t": 0, "people": [{"joints": {}, "target": {"a": 1}}]}\n'),
     "target must be a string", 2),
]
