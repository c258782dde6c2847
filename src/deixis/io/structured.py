"""Reading JSON and YAML files with errors that name the file, the line and what was expected.

Every configuration, camera, calibration and model file the library reads goes through here, so
a missing file, a folder, bytes that are not UTF-8 and a syntax error read the same everywhere.

Limits that keep a hostile file from exhausting memory or the stack: nesting deeper than
:data:`MAX_DEPTH` levels is refused (JSON and YAML), and YAML aliases may not expand a document to
more than :data:`MAX_EXPANSION` times its own node count (a "billion laughs" file is refused at
load, before any value is used or printed).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from deixis.errors import InputError
from deixis.io.paths import check_input_file

__all__ = ["MAX_DEPTH", "MAX_EXPANSION", "json_loads", "load_structured", "parse_structured", "read_text",
           "yaml_document"]

FORMATS = ("json", "yaml")
#: deepest nesting of lists and mappings accepted in a JSON or YAML file
MAX_DEPTH = 64
#: a YAML document's aliases may expand it to at most this many times its nodes (and 100,000)
MAX_EXPANSION = 10
_MIN_EXPANDED = 100_000


def _depth_of(obj: Any) -> int:
    """Nesting depth of parsed JSON (iterative: never recurses)."""
    deepest, stack = 0, [(obj, 1)]
    while stack:
        o, d = stack.pop()
        if isinstance(o, dict):
            o = list(o.values())
        if isinstance(o, list):
            deepest = max(deepest, d)
            if d > MAX_DEPTH:
                return d
            stack.extend((v, d + 1) for v in o if isinstance(v, dict | list))
    return deepest


def json_loads(text: str, where: str) -> Any:
    """``json.loads`` with errors that name ``where`` and the line, and the nesting cap."""
    try:
        obj = json.loads(text)
    except json.JSONDecodeError as exc:
        raise InputError(f"{where} line {exc.lineno}: not valid JSON ({exc.msg})") from None
    except RecursionError:
        raise InputError(f"{where}: JSON nested deeper than {MAX_DEPTH} levels") from None
    if _depth_of(obj) > MAX_DEPTH:
        raise InputError(f"{where}: JSON nested deeper than {MAX_DEPTH} levels")
    return obj


def _capped_loader() -> Any:
    import yaml

    class CappedLoader(yaml.SafeLoader):  # type: ignore[misc]  # PyYAML ships no type stubs
        """SafeLoader that refuses nesting deeper than MAX_DEPTH while composing."""

        _depth = 0
        where = ""

        def compose_node(self, parent: Any, index: Any) -> Any:
            self._depth += 1
            try:
                if self._depth > MAX_DEPTH:
                    mark = self.peek_event().start_mark
                    raise InputError(f"{self.where} line {mark.line + 1}: YAML nested deeper than "
                                     f"{MAX_DEPTH} levels")
                return super().compose_node(parent, index)
            finally:
                self._depth -= 1

    return CappedLoader


def _check_expansion(node: Any, where: str) -> None:
    """Refuse a node graph whose aliases expand it far beyond its size (billion laughs)."""
    import yaml

    size: dict[int, int] = {}
    order: list[Any] = []
    stack = [node]
    while stack:  # post-order over the shared node graph, each node once
        n = stack.pop()
        if id(n) in size:
            continue
        size[id(n)] = -1
        order.append(n)
        if isinstance(n, yaml.SequenceNode):
            stack.extend(n.value)
        elif isinstance(n, yaml.MappingNode):
            stack.extend(v for kv in n.value for v in kv)
    limit = max(_MIN_EXPANDED, MAX_EXPANSION * len(order))
    for n in reversed(order):  # children come after parents in `order`
        if isinstance(n, yaml.SequenceNode):
            kids: Any = n.value
        elif isinstance(n, yaml.MappingNode):
            kids = [v for kv in n.value for v in kv]
        else:
            kids = ()
        total = 1 + sum(max(size.get(id(k), 1), 1) for k in kids)
        if total > limit:
            raise InputError(f"{where} line {n.start_mark.line + 1}: YAML aliases expand the document beyond "
                             f"{limit} values (an alias bomb?); refusing it")
        size[id(n)] = total


def yaml_document(text: str, where: str) -> tuple[Any, Any]:
    """Safe-load one YAML document with the depth and alias caps: ``(data, root node)``.

    The node (None for an empty document) carries line numbers for messages.
    """
    import yaml

    loader = _capped_loader()(text)
    loader.where = where
    try:
        node = loader.get_single_node()
        if node is None:
            return None, None
        _check_expansion(node, where)
        return loader.construct_document(node), node
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        line = f" line {mark.line + 1}" if mark is not None else ""
        problem = getattr(exc, "problem", None) or "syntax error"
        raise InputError(f"{where}{line}: not valid YAML ({problem})") from None
    except RecursionError:
        raise InputError(f"{where}: YAML nested deeper than {MAX_DEPTH} levels") from None
    finally:
        loader.dispose()


def read_text(path: str | Path, what: str, *, allow_empty: bool = False) -> str:
    """The UTF-8 text of ``path``; ``what`` names the file in errors ("camera file")."""
    p = Path(path)
    check_input_file(p, what)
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
        return yaml_document(text, where)[0]
    if fmt == "json":
        return json_loads(text, where)
    raise InputError(f"format must be one of {FORMATS}, got {fmt!r}")


def load_structured(path: str | Path, what: str, *, fmt: str | None = None, allow_empty: bool = False) -> Any:
    """Read and parse a JSON or YAML file; ``fmt=None`` picks YAML for .yaml/.yml, else JSON."""
    p = Path(path)
    text = read_text(p, what, allow_empty=allow_empty)
    if fmt is None:
        fmt = "yaml" if p.suffix.lower() in (".yaml", ".yml") else "json"
    return parse_structured(text, f"{what} {p}", fmt)
