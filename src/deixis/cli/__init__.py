"""The ``deixis`` command line: a thin layer over the library.

Every command prints its results; bad input exits with status 2 and a one-line message (no
traceback unless ``--debug``).
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import sys
import traceback
import warnings
from collections.abc import Callable, Sequence
from typing import Any

from deixis.errors import DeixisError, InputError

__all__ = ["build_parser", "dumps", "main", "register"]

log = logging.getLogger("deixis")

Command = Callable[[argparse.Namespace], int]
Builder = Callable[[argparse.ArgumentParser], None]
_COMMANDS: dict[str, tuple[Command, Builder, str]] = {}


def register(name: str, run: Command, build: Builder, help_text: str) -> None:
    """Add a sub-command: ``build`` adds its arguments, ``run`` executes it."""
    _COMMANDS[name] = (run, build, help_text)


def _json_default(o: Any) -> Any:
    import numpy as np

    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, np.floating | np.integer):
        return o.item()
    if isinstance(o, np.bool_):
        return bool(o)
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


def dumps(obj: Any) -> str:
    """JSON text of ``obj`` (numpy values converted)."""
    return json.dumps(obj, default=_json_default)


# --------------------------------------------------------------------------------------------
# entry point


def _load_commands() -> None:
    # each module registers its commands on import
    from deixis.cli import batch, data, demo, estimate, perception, referencing, run, scene  # noqa: F401


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``deixis`` with every registered sub-command."""
    _load_commands()
    parser = argparse.ArgumentParser(
        prog="deixis",
        description="Understand human pointing from an RGB-D camera.",
    )
    parser.add_argument("--debug", action="store_true", help="show tracebacks and debug logs")
    parser.add_argument("-v", "--verbose", action="store_true", help="log progress")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, (_, build, help_text) in _COMMANDS.items():
        sp = sub.add_parser(name, help=help_text, description=help_text)
        build(sp)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status (0 ok, 1 failure, 2 bad input)."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse exits 2 on bad usage, 0 on --help
        return int(exc.code or 0)
    if not args.debug:
        # MediaPipe's C++ core logs through glog/absl to stderr; the CLI keeps its output clean
        os.environ.setdefault("GLOG_minloglevel", "2")
        os.environ.setdefault("TF_CPP_MIN_LOG_LEVEL", "2")
        warnings.filterwarnings("ignore", message=r"SymbolDatabase\.GetPrototype")
    logging.basicConfig(
        level=logging.DEBUG if args.debug else (logging.INFO if args.verbose else logging.WARNING),
        format="%(levelname)s %(name)s: %(message)s",
    )
    if not args.command:
        parser.print_help()
        return 2
    run = _COMMANDS[args.command][0]
    try:
        return run(args)
    except (DeixisError, ValueError, TypeError, OSError) as exc:
        if args.debug:
            traceback.print_exc()
        kind = "bad input" if isinstance(exc, ValueError | TypeError | OSError) else "error"
        print(f"deixis {args.command}: {kind}: {exc}", file=sys.stderr)
        return 2 if kind == "bad input" or isinstance(exc, InputError) else 1
    except KeyboardInterrupt:
        print(f"deixis {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
