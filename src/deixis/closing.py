"""The one context-manager rule of sources and sinks: ``with`` calls ``close()`` at the end.

Example:
    >>> class Log(Closing):
    ...     def close(self) -> None:
    ...         print("closed")
    >>> with Log():
    ...     pass
    closed
"""

from __future__ import annotations

from typing import Self

__all__ = ["Closing"]


class Closing:
    """A resource with ``close()`` (idempotent) that is also a context manager."""

    def close(self) -> None:
        """Release what the object holds (nothing here)."""

    def __enter__(self) -> Self:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
