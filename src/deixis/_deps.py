"""Lazy import of optional dependencies with a message that says how to install them."""

from __future__ import annotations

import importlib
from types import ModuleType

from deixis.errors import MissingDependencyError

__all__ = ["require"]


def require(module: str, extra: str, *, package: str | None = None) -> ModuleType:
    """Import ``module`` or raise :class:`MissingDependencyError` naming the extra.

    Args:
        module: dotted module name, e.g. ``"mediapipe"``.
        extra: the deixis extra that provides it, e.g. ``"mediapipe"``.
        package: the PyPI name when it differs from the module name.

    Example:
        >>> np = require("numpy", "core")
    """
    try:
        return importlib.import_module(module)
    except ImportError as exc:
        name = package or module.split(".")[0]
        raise MissingDependencyError(
            f"{name} is needed for this feature but is not installed; "
            f"install with: pip install 'deixis[{extra}]'"
        ) from exc
