"""Scenes as plain dicts (the JSON of scenes/*.json) and overrides by path.

A path names a field by its proto name (or lowerCamelCase, as in the JSON),
with `[k]` for the k-th entry of a list, as in `segfill sweep`:

    apply_overrides(scene, {"materials[0].alpha": 4e-5,
                            "chute.feed_velocity": 0.3,
                            "numerics.end.max_time": 2.0})

Missing intermediate messages are created; a list index past the end, or a
path through a number, is an error naming the path. Unknown field names are
reported when the scene is converted to the proto (to_proto).
"""

from __future__ import annotations

import copy
import json
import os
import re
from typing import Any, Dict, List, Mapping, Optional, Tuple

_SEGMENT = re.compile(r"^([A-Za-z_][A-Za-z0-9_]*)((?:\[-?\d+\])*)$")
_INDEX = re.compile(r"\[(-?\d+)\]")


class SceneError(ValueError):
    """A scene that cannot be read, overridden or converted."""


def _camel(name: str) -> str:
    head, *rest = name.split("_")
    return head + "".join(w[:1].upper() + w[1:] for w in rest)


def parse_path(path: str) -> List[Tuple[str, List[int]]]:
    """'materials[0].alpha' -> [('materials', [0]), ('alpha', [])]."""
    if not isinstance(path, str) or not path:
        raise SceneError("override path must be a non-empty string, not %r" % (path,))
    out = []
    for seg in path.split("."):
        m = _SEGMENT.match(seg)
        if not m:
            raise SceneError("bad override path %r (segment %r): use name, name[k]" % (path, seg))
        out.append((m.group(1), [int(i) for i in _INDEX.findall(m.group(2))]))
    return out


def _key(d: Mapping[str, Any], name: str) -> str:
    if name in d:
        return name
    camel = _camel(name)
    if camel in d:
        return camel
    return name


def set_path(scene: Dict[str, Any], path: str, value: Any) -> None:
    """Sets one field of the dict `scene` in place."""
    segments = parse_path(path)
    node: Any = scene
    for n, (name, indices) in enumerate(segments):
        last = n == len(segments) - 1
        if not isinstance(node, dict):
            raise SceneError("override %r: %s is not a message" % (path, ".".join(
                s[0] for s in segments[:n]) or "scene"))
        key = _key(node, name)
        if not indices:
            if last:
                node[key] = copy.deepcopy(value)
            else:
                node = node.setdefault(key, {})
            continue
        lst = node.get(key)
        if not isinstance(lst, list):
            raise SceneError("override %r: %s is not a list in this scene" % (path, name))
        for j, k in enumerate(indices):
            if not -len(lst) <= k < len(lst):
                raise SceneError("override %r: %s has %d entries, no [%d]" % (path, name, len(lst), k))
            if last and j == len(indices) - 1:
                lst[k] = copy.deepcopy(value)
            else:
                lst = lst[k]
        node = lst


def get_path(scene: Mapping[str, Any], path: str, default: Any = None) -> Any:
    """The value at `path` in the dict `scene`, else default."""
    node = scene
    for name, indices in parse_path(path):
        if not isinstance(node, dict):
            return default
        key = _key(node, name)
        if key not in node:
            return default
        node = node[key]
        for k in indices:
            if not isinstance(node, list) or not -len(node) <= k < len(node):
                return default
            node = node[k]
    return node


def apply_overrides(scene: Mapping[str, Any],
                    overrides: Optional[Mapping[str, Any]] = None) -> Dict[str, Any]:
    """A deep copy of `scene` (a dict) with every path of `overrides` set."""
    out: Dict[str, Any] = copy.deepcopy(dict(scene))
    for path, value in (overrides or {}).items():
        set_path(out, path, value)
    return out


def load_scene(source: Any) -> Dict[str, Any]:
    """A scene dict from a dict (copied), a JSON string, a JSON file path or a
    segfill.v1.Scene."""
    if isinstance(source, dict):
        return copy.deepcopy(source)
    if hasattr(source, "DESCRIPTOR") and source.DESCRIPTOR.full_name == "segfill.v1.Scene":
        from google.protobuf import json_format

        return json_format.MessageToDict(source, preserving_proto_field_name=True)
    if isinstance(source, os.PathLike) or (isinstance(source, str) and not source.lstrip().startswith("{")):
        path = os.fspath(source)
        try:
            with open(path, encoding="utf-8") as f:
                return json.load(f)
        except (OSError, ValueError) as e:
            raise SceneError("cannot read scene %s: %s" % (path, e)) from None
    if isinstance(source, str):
        try:
            return json.loads(source)
        except ValueError as e:
            raise SceneError("scene is not valid JSON: %s" % e) from None
    raise SceneError("a scene is a dict, a JSON string or a file path, not %s" % type(source).__name__)


def to_proto(scene: Any) -> Any:
    """segfill.v1.Scene from a dict (or an existing Scene)."""
    from google.protobuf import json_format

    from ._stubs import scene_pb2

    if isinstance(scene, scene_pb2.Scene):
        return scene
    try:
        return json_format.ParseDict(scene, scene_pb2.Scene())
    except json_format.ParseError as e:
        raise SceneError("scene does not match segfill.v1.Scene: %s" % e) from None
