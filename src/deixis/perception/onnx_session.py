"""Loading a user-supplied ONNX model (extra ``onnx``): one check of the file, one session.

Example:
    >>> session, name, shape = onnx_session("hands.onnx", "detector model")  # doctest: +SKIP
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from deixis._deps import require
from deixis.errors import InputError

__all__ = ["onnx_session"]


def onnx_session(model_path: str | Path, what: str, *, onnx_suffix: bool = False) -> tuple[Any, str, list[Any]]:
    """An onnxruntime CPU session of ``model_path``, its first input's name and shape.

    Args:
        model_path: the ``.onnx`` file.
        what: names the file in errors ("gesture model").
        onnx_suffix: refuse a file whose name does not end in ``.onnx``.

    Raises:
        InputError: the file is missing, has another suffix (``onnx_suffix``) or does not load.
        MissingDependencyError: onnxruntime is not installed.
    """
    ort = require("onnxruntime", "onnx")
    p = Path(model_path)
    if not p.is_file():
        raise InputError(f"{what} {p} does not exist")
    if onnx_suffix and p.suffix.lower() != ".onnx":
        raise InputError(f"{what} {p} must be an .onnx file")
    try:
        session = ort.InferenceSession(str(p), providers=["CPUExecutionProvider"])
    except Exception as exc:  # onnxruntime raises its own exception types
        raise InputError(f"{what} {p} is not a loadable ONNX model: {exc}") from None
    inp = session.get_inputs()[0]
    return session, str(inp.name), list(inp.shape)
