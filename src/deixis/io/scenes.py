"""Scene files: YAML with ``planes`` and ``targets`` (see :mod:`deixis.targets`), read safely,
with errors that name the file and the line of the bad entry.

Example:
    >>> scene = load_scene("scene.yaml")  # doctest: +SKIP
"""

from __future__ import annotations

from pathlib import Path

from deixis.io.structured import read_text
from deixis.targets import Scene, scene_from_dict

__all__ = ["load_scene"]


def load_scene(path: str | Path) -> Scene:
    """Load a scene YAML (safe loading); errors name the file and line of the bad entry."""
    import yaml

    from deixis.io.structured import yaml_document

    p = Path(path)
    text = read_text(p, "scene file", allow_empty=True)
    data, node = yaml_document(text, f"scene file {p}")
    lines: dict[tuple[str, int], int] = {}
    if isinstance(node, yaml.MappingNode):
        for key, val in node.value:
            if isinstance(val, yaml.SequenceNode):
                for i, item in enumerate(val.value):
                    lines[(key.value, i)] = item.start_mark.line + 1
    return scene_from_dict(data, str(p), lines)
