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
"""

from __future__ import annotations

__all__ = [
    "DeixisError",
    "InputError",
    "InputTypeError",
    "MissingDependencyError",
    "OutputExistsError",
    "SourceError",
]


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
