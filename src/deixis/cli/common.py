"""What every command module shares: registration of sub-commands, JSON output, one-line
messages. (Kept apart from :mod:`deixis.cli` so that commands do not import the package that
imports them.)"""

from __future__ import annotations

import argparse
import json
from collections.abc import Callable
from typing import Any

from deixis.outputs.jsonl import finite_json

__all__ = ["COMMANDS", "dumps", "finite_json", "one_line", "register"]

_MESSAGE_LIMIT = 600

Command = Callable[[argparse.Namespace], int]
Builder = Callable[[argparse.ArgumentParser], None]
COMMANDS: dict[str, tuple[Command, Builder, str]] = {}


def register(name: str, run: Command, build: Builder, help_text: str) -> None:
    """Add a sub-command: ``build`` adds its arguments, ``run`` executes it."""
    COMMANDS[name] = (run, build, help_text)


def dumps(obj: Any) -> str:
    """JSON text of ``obj`` (numpy values converted; NaN and infinity become null)."""
    return json.dumps(finite_json(obj), allow_nan=False)


def one_line(text: str, limit: int = _MESSAGE_LIMIT) -> str:
    """A message on one line, at most ``limit`` characters (paths with newlines, huge values)."""
    text = " ".join(str(text).replace("\r", "\n").split("\n")).strip()
    return text if len(text) <= limit else text[: limit - 3] + "..."


