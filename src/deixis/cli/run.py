"""``deixis run SOURCE``: the live pipeline from a folder, a bag, a RealSense or synthetic frames
to events, recordings and visualisation."""

from __future__ import annotations

import argparse
import os
import signal
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Any

from deixis.cli.common import one_line, register
from deixis.errors import InputError

if TYPE_CHECKING:
    from deixis.pipeline import FrameResult


def _build(p: argparse.ArgumentParser) -> None:
    p.add_argument("source", help="an image folder (color/ depth/ camera.json), a data set in the seed's layout, "
                   "a ROS bag (.bag, .db3, .mcap or a rosbag2 folder), 'realsense' (a live camera), "
                   "'realsense:REC.bag' (a RealSense recording) or 'synth' (synthetic people pointing)")
    p.add_argument("--config", type=Path, default=None, help="pipeline YAML")
    p.add_argument("--scene", type=Path, default=None,
                   help="scene YAML (planes and targets, see the README); 'example': the shipped example scene")
    p.add_argument("--calibration", type=Path, default=None, help="calibration profiles (JSON)")
    p.add_argument("--camera", type=Path, default=None,
                   help="camera file (image folders, seed data sets; default: the folder's camera.json)")
    from deixis.cli.estimate import _methods_help
    from deixis.pipeline.config import RAY_MODEL_NAMES, PipelineConfig

    dflt = PipelineConfig()  # the options override the --config file, whose keys default to these
    p.add_argument("--ray-models", default=None,
                   help=f"comma-separated ray models, any of {', '.join(RAY_MODEL_NAMES)} "
                        f"(default: {','.join(dflt.ray_models)}; the first makes the episodes)")
    p.add_argument("--detector", default=None, choices=["mediapipe", "onnx", "darknet", "truth"],
                   help=f"hand and person detector (default: {dflt.detector}; synth: truth, the generator's boxes)")
    p.add_argument("--gesture", default=None, choices=["landmarks", "cnn", "truth"],
                   help=f"pointing-gesture classifier (default: {dflt.gesture}; synth: truth)")
    p.add_argument("--method", default=None, help=f"hand direction method: {_methods_help()}")
    p.add_argument("--events", type=Path, default=None,
                   help="events, JSON Lines (flushed per event); '-': standard output")
    p.add_argument("--frames-out", type=Path, default=None,
                   help="per-frame results, JSON Lines: people, hands, arm decisions with reasons, rays; "
                        "'-': standard output")
    p.add_argument("--record", type=Path, default=None, help="MCAP recording for Foxglove")
    p.add_argument("--ros-out", type=Path, default=None, help="ROS 2 bag of results")
    p.add_argument("--foxglove", action="store_true", help="serve live visualisation (Foxglove WebSocket)")
    p.add_argument("--host", default="127.0.0.1", help="interface of the Foxglove server (default loopback)")
    p.add_argument("--port", type=int, default=8765, help="port of the Foxglove server")
    p.add_argument("--overlay", type=Path, default=None, help="folder for annotated frames")
    p.add_argument("--frames", type=int, default=None, help="synth: number of frames (default 120); others: at most N")
    p.add_argument("--color-topic", default=None, help="bags: colour image topic (default: found by type)")
    p.add_argument("--depth-topic", default=None, help="bags: depth image topic (default: found by type)")
    p.add_argument("--info-topic", default=None, help="bags: CameraInfo topic (default: found by type)")
    p.add_argument("--follow-symlinks", action="store_true",
                   help="image folders: read frames and camera.json that are symbolic links out of the folder")
    p.add_argument("--overwrite", action="store_true", help="replace existing output files")
    p.add_argument("--fsync-interval", type=float, default=1.0,
                   help="seconds between fsyncs of the event log (0: after every event)")
    p.add_argument("--resume", action="store_true",
                   help="continue a finite source after the last frame the --events file records")
    p.add_argument("--quiet", action="store_true", help="no progress or status line")


def open_source(spec: str, args: argparse.Namespace) -> Any:
    """The source named on the command line (see ``deixis run --help``)."""
    from deixis.batch.recordings import open_source as _open

    scene = None
    if spec == "synth" and args.scene is not None:
        from deixis.io.scenes import load_scene

        scene = load_scene(args.scene)
    return _open(spec, args.camera, start=getattr(args, "start", 0), frames=args.frames, scene=scene,
                 topics={"color": args.color_topic, "depth": args.depth_topic, "info": args.info_topic},
                 follow_symlinks=getattr(args, "follow_symlinks", False))


def check_run_args(args: argparse.Namespace) -> None:
    """Ranges of the numeric options, and no output that is, holds or lies inside an input."""
    import math

    from deixis.io.paths import check_outputs_apart

    if args.frames is not None and args.frames < 1:
        raise InputError(f"--frames must be >= 1, got {args.frames}")
    if not (math.isfinite(args.fsync_interval) and args.fsync_interval >= 0):
        raise InputError(f"--fsync-interval must be a finite number of seconds >= 0, got {args.fsync_interval}")
    if not 0 < args.port < 65536:
        raise InputError(f"--port must be in 1..65535, got {args.port}")
    src = None if args.source in ("synth", "realsense") else args.source.removeprefix("realsense:")
    check_outputs_apart({"--events": args.events, "--record": args.record, "--ros-out": args.ros_out,
                         "--overlay": args.overlay, "--frames-out": getattr(args, "frames_out", None)},
                        {"SOURCE": src, "--config": args.config, "--scene": args.scene,
                         "--calibration": args.calibration, "--camera": args.camera})


def _stdout_option(args: argparse.Namespace) -> str | None:
    """The one JSON Lines option given as '-' (standard output), now pointing at /dev/stdout."""
    given = [opt for opt, attr in (("--events", "events"), ("--frames-out", "frames_out"))
             if getattr(args, attr) is not None and str(getattr(args, attr)) == "-"]
    if len(given) > 1:
        raise InputError("--events and --frames-out cannot both be '-' (standard output); give one a file")
    if given and args.resume:
        raise InputError("--resume reads the --events file of the interrupted run; '-' is not a file")
    for opt in given:
        setattr(args, opt.removeprefix("--").replace("-", "_"), STDOUT)
    return given[0] if given else None


#: where '-' writes: the process' standard output (a terminal, a pipe or the shell's redirect)
STDOUT = Path("/dev/stdout")


def _quiet_stdout() -> None:
    """Point standard output at /dev/null once its reader has gone, so that Python's last flush
    at exit does not fail on the closed pipe."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
    except (OSError, ValueError):  # no real stdout (a notebook, a test's capture)
        pass


def _check_resumable(args: argparse.Namespace) -> None:
    if args.events is None or not args.events.is_file():
        raise InputError("--resume needs the --events file of the interrupted run")
    if args.source in ("realsense",) or args.source.startswith("realsense:"):
        raise InputError("--resume works with finite sources (folders, data sets, bags, synth)")


def _sinks(args: argparse.Namespace, scene: Any) -> list[Any]:
    sinks: list[Any] = []
    if args.frames_out is not None:
        from deixis.outputs.frames import FramesJsonlSink

        sinks.append(FramesJsonlSink(args.frames_out, overwrite=args.overwrite or args.frames_out == STDOUT))
    if args.overlay is not None:
        from deixis.outputs.overlay import OverlaySink

        sinks.append(OverlaySink(args.overlay, overwrite=args.overwrite, scene=scene))
    if args.ros_out is not None:
        from deixis.outputs.rosbag import Ros2BagSink

        sinks.append(Ros2BagSink(args.ros_out, overwrite=args.overwrite))
    if args.record is not None or args.foxglove:
        from deixis.outputs.foxglove import FoxgloveSink

        sinks.append(FoxgloveSink(serve=args.foxglove, host=args.host, port=args.port, mcap_path=args.record,
                                  overwrite=args.overwrite, scene=scene))
    return sinks


def _run(args: argparse.Namespace) -> int:
    from deixis._progress import progress
    from deixis.io.paths import scene_argument
    from deixis.pipeline import EpisodeRecord, load_config, pipeline_from_config

    args.scene = scene_argument(args.scene)
    cfg = load_config(args.config)
    over: dict[str, Any] = {"scene": str(args.scene) if args.scene else None,
                            "calibration": str(args.calibration) if args.calibration else None,
                            "detector": args.detector, "gesture": args.gesture, "method": args.method,
                            "ray_models": [m.strip() for m in args.ray_models.split(",")] if args.ray_models else None}
    if args.source == "synth":
        over["detector"] = over["detector"] or "truth"
        over["gesture"] = over["gesture"] or "truth"
    cfg = cfg.override(**over)
    piped = _stdout_option(args)
    check_run_args(args)
    report = sys.stderr if piped else sys.stdout  # standard output carries the JSON Lines alone
    args.start = 0
    events, state = None, None
    from deixis.outputs import resume as rs
    from deixis.outputs.jsonl import JsonlEventSink

    if args.resume:
        _check_resumable(args)
        # the lock first, so no other run changes the log while it is read and repaired
        events = JsonlEventSink(args.events, append=True, fsync_interval_s=args.fsync_interval)
        try:
            state = rs.read_log(args.events)
            args.start = state.start
            source = open_source(args.source, args)
            rs.check_header(state, args.source, source, cfg, args.events)
        except BaseException:
            events.close()
            raise
        rs.apply_resume(events, state)
        print(f"resuming after frame {args.start - 1}"
              + (f"; {len(state.open_episodes)} open episode(s) ended as interrupted" if state.open_episodes else ""),
              file=sys.stderr)
    else:
        source = open_source(args.source, args)
    sinks: list[Any] = []
    try:
        pipe = pipeline_from_config(cfg)
        sinks = _sinks(args, pipe.scene)
        if events is None and args.events is not None:  # last: a refused output leaves no new log
            events = JsonlEventSink(args.events, overwrite=args.overwrite or args.events == STDOUT,
                                    fsync_interval_s=args.fsync_interval,
                                    header=rs.log_header(args.source, source, cfg))
        if events is not None:
            sinks.insert(0, events)
    except BaseException:
        for s in [events, *sinks]:
            if s is not None:
                s.close()
        source.close()
        raise
    stop = {"flag": False}

    def on_signal(signum: int, _frame: Any) -> None:
        stop["flag"] = True

    old = signal.signal(signal.SIGTERM, on_signal)
    n, pointing_frames, t0, last = 0, 0, time.perf_counter(), 0.0
    episodes: list[EpisodeRecord] = []
    failed = None
    first_error = ""
    try:
        total = source.length
        if args.frames is not None and args.source != "synth" and total is not None:
            total = min(total, args.frames)
        from deixis.sources.base import prefetch

        feed = source if source.live else prefetch(iter(source))  # files: decode ahead in a thread
        if args.start and not hasattr(source, "start"):  # sources without a start index: skip ahead
            feed = (item for item in feed if item.index >= args.start)
        def halt() -> bool:
            return stop["flag"] or failed is not None or (args.frames is not None and pipe.items_read >= args.frames)

        if getattr(source, "stills", False):  # unrelated samples: no episode may join two of them
            import itertools

            it: Iterator[FrameResult] = itertools.chain.from_iterable(
                pipe.run([item], sinks, stop=halt) for item in itertools.takewhile(lambda _: not halt(), feed))
        else:
            it = pipe.run(feed, sinks, stop=halt)
        bar = progress(it, total=total, desc="run", enabled=not args.quiet and not source.live)
        for res in bar:
            failed = failed or next((s.failed for s in sinks if getattr(s, "failed", None) is not None), None)
            if res.meta.get("final"):  # the closing result of a finite source is not a frame
                episodes += res.ended_episodes
                continue
            n += 1
            first_error = first_error or res.error
            pointing_frames += bool(res.rays)
            episodes += res.ended_episodes
            if source.live and not args.quiet and time.perf_counter() - last > 1.0:
                last = time.perf_counter()
                fps = n / max(last - t0, 1e-9)
                print(f"\r{fps:5.1f} fps  people {len(res.people)}  pointing {len(res.rays) > 0}  "
                      f"dropped {pipe.frames_dropped}   ", end="", file=sys.stderr, flush=True)
    except KeyboardInterrupt:
        print("\ninterrupted: closing outputs", file=sys.stderr)
    finally:
        signal.signal(signal.SIGTERM, old)
        for s in sinks:
            try:
                s.close()
            except Exception as exc:  # closing one output must not keep the others open
                print(f"could not close {getattr(s, 'name', s)}: {one_line(str(exc))}", file=sys.stderr)
                failed = failed or exc
        failed = failed or next((s.failed for s in sinks if getattr(s, "failed", None) is not None), None)
        source.close()
        pipe.close()
    dt = time.perf_counter() - t0
    print(f"{n} frames in {dt:.1f} s ({n / max(dt, 1e-9):.1f} fps), {pipe.frames_dropped} dropped, "
          f"{pointing_frames} with pointing, {len(episodes)} episode(s)", file=report)
    offset = events.episode_offset if events is not None else 0
    for d in episodes:
        aim = f"-> {d.target} ({d.plane})" if d.target else (
            f"-> the {d.plane}" if d.plane else "-> nothing (no scene)" if pipe.scene is None else "-> nothing")
        print(f"  episode {d.episode + offset}: person {d.person} {d.arm} "
              f"{d.t_start:.2f}-{d.t_end or 0:.2f} s {aim}", file=report)
    if failed is not None and any(getattr(s, "reader_gone", False) and getattr(s, "path", None) == STDOUT
                                  for s in sinks):
        # `deixis run ... --frames-out - | head`: the reader has what it wanted; end like a filter
        _quiet_stdout()
        print(f"deixis run: standard output closed by its reader after frame {n - 1}; run stopped", file=sys.stderr)
        return 0
    if failed is not None:
        print(one_line(f"deixis run: write failed, run stopped after frame {n - 1}: {failed}"), file=sys.stderr)
        return 1
    if n and pipe.frames_seen == 0:  # every frame unreadable: bad input, not a run with nobody pointing
        raise InputError(f"{args.source}: none of its {n} frame(s) could be read; the first: {first_error}")
    return 0


register("run", _run, _build, "run the pointing pipeline on a camera, a recording or synthetic frames")
