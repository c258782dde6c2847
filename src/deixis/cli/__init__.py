"""The ``deixis`` command line: a thin layer over the library.

Every command prints its results; bad input exits with status 2 and a one-line message (no
traceback unless ``--debug``).
"""

from __future__ import annotations

import argparse
import errno
import logging
import os
import sys
import traceback
import warnings
from collections.abc import Sequence

from deixis.cli.common import COMMANDS as _COMMANDS
from deixis.cli.common import dumps, finite_json, one_line, register
from deixis.errors import DeixisError, InputError, InputTypeError, OutputExistsError

__all__ = ["build_parser", "dumps", "finite_json", "main", "one_line", "register"]

log = logging.getLogger("deixis")

# --------------------------------------------------------------------------------------------
# entry point


def _load_commands() -> None:
    # each module registers its commands on import
    from deixis.cli import batch, data, demo, estimate, perception, referencing, run, scene  # noqa: F401


_GLOBAL_FLAGS = {"--debug": "debug", "-v": "verbose", "--verbose": "verbose", "--version": "version"}
#: OSError numbers that mean an output could not be written (exit 1, not "bad input")
_WRITE_ERRNOS = {errno.ENOSPC, errno.EDQUOT, errno.EROFS, errno.EIO, errno.EFBIG}


class _Formatter(argparse.ArgumentDefaultsHelpFormatter):
    """Shows every option's default; options without help text still show it."""

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        if action.default is None or action.default is argparse.SUPPRESS or action.default is False:
            return text
        if "%(default)" in text or "default" in text.lower() or action.option_strings == []:
            return text
        return (text + " " if text else "") + "(default: %(default)s)"


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``deixis`` with every registered sub-command."""
    _load_commands()
    parser = argparse.ArgumentParser(
        prog="deixis", formatter_class=_Formatter,
        description="Understand human pointing from an RGB-D camera. --debug, -v and --max-pixels may "
                    "stand anywhere on the line.",
    )
    parser.add_argument("--debug", action="store_true", help="show tracebacks and debug logs")
    parser.add_argument("-v", "--verbose", action="store_true",
                        help="log progress (and keep MediaPipe's native log lines)")
    parser.add_argument("--version", action="store_true", help="print the version and exit")
    parser.add_argument("--max-pixels", type=int, default=None,
                        help="largest image accepted, in pixels (default 50,000,000; env DEIXIS_MAX_PIXELS)")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    commands: dict[str, argparse.ArgumentParser] = {}
    for name, (_, build, help_text) in _COMMANDS.items():
        sp = sub.add_parser(name, help=help_text, description=help_text, formatter_class=_Formatter)
        build(sp)
        commands[name] = sp
    parser.set_defaults(_parsers=commands)
    return parser


def _parse(parser: argparse.ArgumentParser, argv: list[str]) -> argparse.Namespace:
    """``parser.parse_args``, but an unknown option is reported by its command's parser (its
    usage, "deixis run: error: ..."), not by the top-level one."""
    args, extra = parser.parse_known_args(argv)
    commands = vars(args).pop("_parsers", {})  # the namespace keeps only the options
    if extra:
        commands.get(getattr(args, "command", None), parser).error(f"unrecognized arguments: {' '.join(extra)}")
    return args


def _split_globals(argv: list[str]) -> tuple[list[str], dict[str, bool]]:
    """Pull --debug, -v/--verbose and --version out of ``argv`` wherever they stand."""
    flags = dict.fromkeys(("debug", "verbose", "version"), False)
    rest: list[str] = []
    pixels: list[str] = []
    i = 0
    while i < len(argv):
        a = argv[i]
        if a == "--":
            rest += argv[i:]
            break
        if a in _GLOBAL_FLAGS:
            flags[_GLOBAL_FLAGS[a]] = True
        elif a == "--max-pixels" and i + 1 < len(argv):
            pixels, i = ["--max-pixels", argv[i + 1]], i + 1
        elif a.startswith("--max-pixels="):
            pixels = [a]
        else:
            rest.append(a)
        i += 1
    return pixels + rest, flags


def _classify(exc: BaseException) -> tuple[int, str]:
    """Exit status and message prefix of an exception that reached the command line."""
    from deixis.errors import MissingDependencyError, OutputWriteError

    name = type(exc).__name__
    if isinstance(exc, MissingDependencyError):
        # the message says what to install (or, for an installed package that does not load,
        # what it lacks); no traceback to ask for
        return 2, "missing dependency" if "could not be loaded" in str(exc) else "missing extra"
    if isinstance(exc, OutputWriteError):
        return 1, "write failed"
    if isinstance(exc, OSError) and exc.errno in _WRITE_ERRNOS:
        return 1, "write failed"
    if isinstance(exc, InputError | InputTypeError | OutputExistsError):
        return 2, "bad input"
    if isinstance(exc, RecursionError):
        return 2, "bad input: nested too deeply"
    if isinstance(exc, MemoryError):
        return 2, "bad input: out of memory (input too large?)"
    if isinstance(exc, OverflowError):
        return 2, "bad input: a number is too large"
    if isinstance(exc, UnicodeError):
        return 2, "bad input: not valid text"
    if isinstance(exc, ValueError | OSError | TypeError):
        return 2, "bad input"
    if type(exc).__module__.startswith("cv2") or name == "error" and "cv2" in repr(type(exc)):
        return 2, "bad input: OpenCV could not process it"
    if isinstance(exc, DeixisError):
        return 1, "error"
    return 1, f"internal error ({name})"


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status (0 ok, 1 failure, 2 bad input, 130 Ctrl-C)."""
    console = argv is None
    argv, flags = _split_globals(list(sys.argv[1:] if argv is None else argv))
    if flags["version"]:
        from deixis import __version__

        print(f"deixis {__version__}")
        return 0
    if not (flags["debug"] or flags["verbose"]):
        # MediaPipe's C++ core logs through glog/absl to stderr; set before it is imported
        os.environ.setdefault("GLOG_minloglevel", "2")
        os.environ.setdefault("TF_CPP_MIN_LOG_LEVEL", "2")
        warnings.filterwarnings("ignore", message=r"SymbolDatabase\.GetPrototype")
        if console:
            from deixis.cli.native_log import filter_native_stderr

            filter_native_stderr()
    parser = build_parser()
    try:
        args = _parse(parser, argv)
    except SystemExit as exc:  # argparse exits 2 on bad usage, 0 on --help
        return int(exc.code or 0)
    args.debug, args.verbose = flags["debug"], flags["verbose"]
    if args.max_pixels is not None:
        if args.max_pixels < 1:
            print(f"deixis: bad input: --max-pixels must be >= 1, got {args.max_pixels}", file=sys.stderr)
            return 2
    logging.basicConfig(
        level=logging.DEBUG if args.debug else (logging.INFO if args.verbose else logging.WARNING),
        format="%(levelname)s %(name)s: %(message)s",
    )
    if not args.command:
        parser.print_help()
        return 2
    run = _COMMANDS[args.command][0]
    old_pixels = os.environ.get("DEIXIS_MAX_PIXELS")
    if args.max_pixels is not None:
        os.environ["DEIXIS_MAX_PIXELS"] = str(args.max_pixels)
    try:
        return run(args)
    except KeyboardInterrupt:
        print(f"deixis {args.command}: interrupted", file=sys.stderr)
        return 130
    except SystemExit:
        raise
    except BaseException as exc:  # every failure becomes one clean line (traceback with --debug)
        if args.debug:
            traceback.print_exc()
        code, kind = _classify(exc)
        note = "" if code == 2 or args.debug or kind == "write failed" else " (rerun with --debug for the traceback)"
        print(one_line(f"deixis {args.command}: {kind}: {exc}{note}"), file=sys.stderr)
        return code
    finally:
        if args.max_pixels is not None:  # main() may run many times in one process (tests, notebooks)
            if old_pixels is None:
                os.environ.pop("DEIXIS_MAX_PIXELS", None)
            else:
                os.environ["DEIXIS_MAX_PIXELS"] = old_pixels


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
