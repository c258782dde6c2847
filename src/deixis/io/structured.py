"""Reading JSON and YAML files with errors that name the file, the line and what was expected.

Every configuration, camera, calibration and model file the library reads goes through here, so
a missing file, a folder, bytes that are not UTF-8 and a syntax error read the same everywhere.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from deixis.errors import InputError

__all__ = ["load_structured", "parse_structured", "read_text"]

FORMATS = ("json", "yaml")


def read_text(path: str | Path, what: str, *, allow_empty: bool = False) -> str:
    """The UTF-8 text of ``path``; ``what`` names the file in errors ("camera file")."""
    p = Path(path)
    if not p.exists():
        raise InputError(f"{what} {p} does not exist")
    if p.is_dir():
        raise InputError(f"{what} {p} is a directory; expected a file")
    try:
        text = p.read_bytes().decode("utf-8")
    except UnicodeDecodeError as exc:
        raise InputError(f"{what} {p} is not UTF-8 text (byte {exc.start})") from None
    if not allow_empty and not text.strip():
        raise InputError(f"{what} {p} is empty")
    return text


def parse_structured(text: str, where: str, fmt: str) -> Any:
    """Parse ``text`` as ``fmt`` ("json" or "yaml", safe loading); ``where`` prefixes errors."""
    if fmt == "yaml":
        import yaml

        try:
            return yaml.safe_load(text)
        except yaml.YAMLError as exc:
            mark = getattr(exc, "problem_mark", None)
            line = f" line {mark.line + 1}" if mark is not None else ""
            problem = getattr(exc, "problem", None) or "syntax error"
            raise InputError(f"{where}{line}: not valid YAML ({problem})") from None
    if fmt == "json":
        try:
            return json.loads(text)
        except json.JSONDecodeError as exc:
            raise InputError(f"{where} line {exc.lineno}: not valid JSON ({exc.msg})") from None
    raise InputError(f"format must be one of {FORMATS}, got {fmt!r}")


def load_structured(path: str | Path, what: str, *, fmt: str | None = None, allow_empty: bool = False) -> Any:
    """Read and parse a JSON or YAML file; ``fmt=None`` picks YAML for .yaml/.yml, else JSON."""
    p = Path(path)
    text = read_text(p, what, allow_empty=allow_empty)
    if fmt is None:
        fmt = "yaml" if p.suffix.lower() in (".yaml", ".yml") else "json"
    return parse_structured(text, f"{what} {p}", fmt)
