"""The exception types deixis raises.

Every error the library raises on bad input is an :class:`InputError`, which is also a
:class:`ValueError`, so ``except ValueError`` keeps working for callers who do not know deixis.
Messages name what was expected and what was found, and where (file, line, key) when known.

- :class:`DeixisError`: base of everything below.
- :class:`InputError` (``ValueError``): a malformed argument, file, config or data set.
- :class:`InputTypeError` (``TypeError``): an argument of the wrong type or dtype.
- :class:`MissingDependencyError` (``ImportError``): an optional extra is not installed.
- :class:`SourceError`: a frame source failed to deliver (camera unplugged, unreadable frame).
- :class:`OutputExistsError` (``FileExistsError``): an output file exists and overwriting was
  not asked for.
- :class:`OutputWriteError` (``OSError``): an output could not be written (full disk, read-only
  folder); the message says what was kept and what was lost.

:func:`shown` is the bounded ``repr`` every message uses for a user's value, so a huge value (a
YAML alias bomb, a 50 MB line) never makes a huge message.
"""

from __future__ import annotations

__all__ = [
    "DeixisError",
    "InputError",
    "InputTypeError",
    "MissingDependencyError",
    "OutputExistsError",
    "OutputWriteError",
    "SourceError",
    "shown",
]

_SHOWN_LIMIT = 80


def shown(value: object, limit: int = _SHOWN_LIMIT, _depth: int = 0) -> str:
    """``repr(value)`` cut to ``limit`` characters, on one line (for error messages).

    Containers are summarised before ``repr`` runs, so a value with millions of elements costs
    nothing: ``shown(list(range(10**6)))`` is ``'list of 1000000 items'``.
    """
    if isinstance(value, list | tuple | dict | set | frozenset):
        try:
            n = len(value)
        except Exception:  # pragma: no cover - len of a builtin container does not fail
            n = -1
        if n > 16 or _depth > 3:
            return f"{type(value).__name__} of {n} items"
        parts: list[str] = []
        budget = limit
        items = value.items() if isinstance(value, dict) else value
        for it in items:
            piece = (f"{shown(it[0], 24, _depth + 1)}: {shown(it[1], 24, _depth + 1)}"
                     if isinstance(value, dict) else shown(it, 24, _depth + 1))
            parts.append(piece)
            budget -= len(piece) + 2
            if budget < 0:
                break
        brackets = {"list": "[]", "tuple": "()", "dict": "{}"}.get(type(value).__name__, "{}")
        open_, close = brackets[0], brackets[1]
        text = open_ + ", ".join(parts) + close
    elif isinstance(value, str | bytes) and len(value) > limit * 4:
        text = repr(value[: limit * 4])
    else:
        try:
            text = repr(value)
        except Exception:  # a repr that fails must not hide the real error
            text = f"<{type(value).__name__}>"
    text = text.replace("\n", "\\n").replace("\r", "\\r")
    return text if len(text) <= limit else text[: limit - 3] + "..."


class DeixisError(Exception):
    """Base class of all deixis errors."""


class InputError(DeixisError, ValueError):
    """Malformed input: the message names what was expected and what was found."""


class InputTypeError(DeixisError, TypeError):
    """An argument of the wrong type or dtype."""


class MissingDependencyError(DeixisError, ImportError):
    """An optional dependency is missing; the message says which extra installs it."""


class SourceError(DeixisError):
    """A frame source could not deliver a frame (unreadable file, device gone, ...)."""


class OutputExistsError(DeixisError, FileExistsError):
    """An output path exists and ``overwrite`` was not given."""


class OutputWriteError(DeixisError, OSError):
    """An output could not be written; the run stops and says what was kept and what was lost."""
