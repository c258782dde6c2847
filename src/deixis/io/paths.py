"""Path rules shared by every command: an output never is, contains or lies inside an input, and
files reached through symbolic links that leave their folder are refused unless asked for.

Example:
    >>> check_outputs_apart({"--out": "a/b.jsonl"}, {"--keypoints": "a/k.jsonl"})  # no error
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

from deixis.errors import InputError, OutputExistsError

__all__ = [
    "EXAMPLE_SCENE",
    "check_input_file",
    "check_inside",
    "check_output_file",
    "check_outputs_apart",
    "scene_argument",
]

#: the example scene shipped with deixis (``--scene example``): a wall, a ceiling, five panels and a cup
EXAMPLE_SCENE = Path(__file__).resolve().parents[1] / "data" / "scenes" / "room.yaml"


def scene_argument(path: str | Path | None) -> Path | None:
    """``--scene``: a file, or ``example`` for :data:`EXAMPLE_SCENE` (when no such file exists)."""
    if path is None:
        return None
    p = Path(path)
    return EXAMPLE_SCENE if str(path) == "example" and not p.exists() else p

PathLike = str | Path | None


def _resolved(p: str | Path) -> Path:
    return Path(p).expanduser().resolve(strict=False)


def check_outputs_apart(outputs: Mapping[str, PathLike], inputs: Mapping[str, PathLike]) -> None:
    """Refuse an output path that is, contains or lies inside an input path (or another output).

    Args:
        outputs: option name -> output path (None entries are ignored).
        inputs: option name -> input path (None entries and non-paths such as ``synth`` ignored).

    Raises:
        InputError: naming both options and paths; nothing has been touched yet.
    """
    ins = {k: _resolved(v) for k, v in inputs.items() if v is not None and Path(v).exists()}
    outs = {k: _resolved(v) for k, v in outputs.items() if v is not None}
    for ok, op in outs.items():
        for ik, ip in ins.items():
            if op == ip:
                raise InputError(f"{ok} {outputs[ok]} is the input {ik} {inputs[ik]}; refusing to write over an input")
            if op in ip.parents:
                raise InputError(f"{ok} {outputs[ok]} contains the input {ik} {inputs[ik]}; "
                                 f"refusing to write there (it could delete the input)")
            if ip in op.parents and ip.is_dir():
                raise InputError(f"{ok} {outputs[ok]} lies inside the input {ik} {inputs[ik]}; "
                                 f"write outputs outside the recording")
    names = list(outs)
    for i, a in enumerate(names):
        for b in names[i + 1:]:
            if outs[a] == outs[b]:
                raise InputError(f"{a} and {b} are the same path {outputs[a]}")


def check_inside(path: Path, folder: Path, what: str, follow_symlinks: bool = False) -> None:
    """Refuse ``path`` if it is a symbolic link that leads outside ``folder`` (or anywhere, when
    it is dangling), unless ``follow_symlinks``."""
    if follow_symlinks or not path.is_symlink():
        return
    target = path.resolve(strict=False)
    root = folder.resolve(strict=False)
    if not target.exists():
        raise InputError(f"{what} {path} is a broken symbolic link")
    if root != target and root not in target.parents:
        raise InputError(f"{what} {path} is a symbolic link to {target}, outside {folder}; "
                         f"pass --follow-symlinks to read it")


def check_input_file(path: Path, what: str, expected: str = "a file") -> None:
    """Refuse an input ``path`` that is a folder, is missing or is not a regular file.

    Args:
        path: the file.
        what: names it in errors ("camera file", "colour image").
        expected: what it should be, for the folder case ("an image file").
    """
    if path.is_dir():
        raise InputError(f"{what} {path} is a directory; expected {expected}")
    if not path.exists():
        raise InputError(f"{what} {path} does not exist")
    if not path.is_file():
        raise InputError(f"{what} {path} is not a regular file")


def check_output_file(path: Path, overwrite: bool, option: str = "") -> None:
    """Refuse an output file ``path`` that is a folder, or that exists unless ``overwrite``.

    Args:
        path: the file to write.
        overwrite: ``--overwrite`` was given.
        option: the command-line option naming it ("--out"), for the folder case.

    Raises:
        InputError: ``path`` is a directory.
        OutputExistsError: ``path`` exists and ``overwrite`` is False.
    """
    if path.is_dir():
        raise InputError(f"{option + ' ' if option else ''}{path} is a directory; expected a file")
    if path.exists() and not overwrite:
        raise OutputExistsError(f"{path} exists; pass --overwrite to replace it")
