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
    name = package or module.split(".")[0]
    try:
        return importlib.import_module(module)
    except ModuleNotFoundError as exc:
        if exc.name is not None and module.split(".")[0] != exc.name.split(".")[0]:
            raise _broken(name, exc) from exc  # the package is there; one of its own imports is not
        raise MissingDependencyError(
            f"{name} is needed for this feature but is not installed; "
            f"install with: pip install 'deixis[{extra}]'"
        ) from exc
    except ImportError as exc:
        raise _broken(name, exc) from exc


def _broken(name: str, exc: ImportError) -> MissingDependencyError:
    """An installed package that does not load (a missing system library, a broken install):
    its own error says what is missing, where "not installed, pip install" would mislead."""
    hint = ""
    if "libusb" in str(exc):
        hint = " (the system library libusb: on Debian/Ubuntu apt-get install libusb-1.0-0)"
    return MissingDependencyError(f"{name} is installed but could not be loaded: {exc}{hint}")
