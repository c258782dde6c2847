"""Keeping MediaPipe's (and OpenCV's, libpng's) native log lines off the terminal.

MediaPipe's graphs log through absl/glog from their own threads straight to file descriptor 2
("INFO: Created TensorFlow Lite XNNPACK delegate", "W0000 ... inference_feedback_manager"), which
environment variables set before import do not all silence. The console script therefore points
fd 2 at a pipe whose reader thread forwards every line except those, while Python's own
``sys.stderr`` (messages, progress bars, logging) writes to the real terminal directly. ``-v`` or
``--debug`` keeps the native lines. A crash (SIGABRT, SIGSEGV) dumps the Python stacks to the
real terminal (:mod:`faulthandler`), since the reader thread may not forward the native
library's last words before the process ends. Only the console script does this (``main()`` called with
``argv=None``): a program that calls ``deixis.cli.main([...])`` keeps its file descriptors.
"""

from __future__ import annotations

import faulthandler
import io
import os
import re
import sys
import threading

__all__ = ["NATIVE_LINE", "filter_native_stderr"]

#: lines of absl/glog/TFLite: "W0000 00:00:...", "I1215 ...", "INFO: Created TensorFlow Lite ...";
#: and OpenCV's and libpng's about an image they could not decode ("[ WARN:0@0.906] global
#: grfmt_png.cpp:779 ...", "libpng error: PNG input buffer is incomplete"), which deixis reports
#: itself, naming the file ("could not be decoded (truncated or not an image)")
NATIVE_LINE = re.compile(
    rb"^(?:[IWE]\d{4} \d\d:\d\d:[\d.]+ +\d+ [\w.]+:\d+\]|INFO: Created TensorFlow Lite|"
    rb"WARNING: All log messages before absl::InitializeLog|\[ ?(?:WARN|INFO):\d+@[\d.]+\] |"
    rb"libpng (?:error|warning): )")
_started = False


def filter_native_stderr() -> None:
    """Filter native log lines out of fd 2 for the rest of the process (idempotent)."""
    global _started
    if _started or sys.stderr is None:
        return
    try:
        sys.stderr.flush()
        real = os.dup(2)
        r, w = os.pipe()
        os.dup2(w, 2)
        os.close(w)
    except OSError:
        return
    _started = True
    sys.stderr = io.TextIOWrapper(io.FileIO(real, "w", closefd=False), line_buffering=True,
                                  write_through=True, errors="backslashreplace")

    def pump() -> None:
        with io.FileIO(r, "r") as fh:
            for line in io.BufferedReader(fh):
                if not NATIVE_LINE.match(line):
                    try:
                        os.write(real, line)
                    except OSError:
                        return

    threading.Thread(target=pump, name="deixis-native-log", daemon=True).start()
    # a native abort may end the process before the reader forwards its last lines: Python's
    # fault handler writes the stacks straight to the real terminal
    faulthandler.enable(file=sys.stderr)
