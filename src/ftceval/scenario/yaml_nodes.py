"""YAML to plain data with positions: ``yaml.compose`` (no object construction at all), then
our own conversion of the node tree, which refuses what a scenario file has no use for.

Refused, each with its line and column: duplicate keys, tags other than the core schema's
(``!!python/object`` and friends), aliases (a YAML bomb cannot expand), non-string keys.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import yaml
from yaml.constructor import SafeConstructor
from yaml.nodes import MappingNode, Node, ScalarNode, SequenceNode

Path = tuple[str | int, ...]

_SCALAR_TAGS = {
    "tag:yaml.org,2002:str",
    "tag:yaml.org,2002:int",
    "tag:yaml.org,2002:float",
    "tag:yaml.org,2002:bool",
    "tag:yaml.org,2002:null",
}
_SEQ_TAG = "tag:yaml.org,2002:seq"
_MAP_TAG = "tag:yaml.org,2002:map"
MAX_NODES = 100_000


@dataclass(frozen=True)
class Position:
    line: int  # 1-based
    column: int  # 1-based


@dataclass(frozen=True)
class YamlIssue:
    position: Position
    message: str


@dataclass(frozen=True)
class Document:
    """Converted data and where each value (``values``) and each mapping key (``keys``) is."""

    data: Any
    values: dict[Path, Position]
    keys: dict[Path, Position]


class YamlError(ValueError):
    def __init__(self, issues: list[YamlIssue]) -> None:
        super().__init__("; ".join(i.message for i in issues))
        self.issues = issues


def _position(node: Node) -> Position:
    return Position(node.start_mark.line + 1, node.start_mark.column + 1)


class _Converter:
    def __init__(self) -> None:
        self.values: dict[Path, Position] = {}
        self.keys: dict[Path, Position] = {}
        self.issues: list[YamlIssue] = []
        self.seen: set[int] = set()
        self.constructor = SafeConstructor()

    def convert(self, node: Node, path: Path) -> Any:
        if id(node) in self.seen:
            self.issues.append(
                YamlIssue(
                    _position(node),
                    "YAML aliases (*name) are not supported in scenarios (anchor here)",
                )
            )
            return None
        self.seen.add(id(node))
        if len(self.seen) > MAX_NODES:
            raise YamlError([YamlIssue(_position(node), f"more than {MAX_NODES} YAML nodes")])
        self.values[path] = _position(node)
        if isinstance(node, ScalarNode):
            return self._scalar(node)
        if isinstance(node, SequenceNode):
            if node.tag != _SEQ_TAG:
                self.issues.append(YamlIssue(_position(node), f"unsupported YAML tag {node.tag}"))
                return None
            return [self.convert(item, (*path, i)) for i, item in enumerate(node.value)]
        if isinstance(node, MappingNode):
            if node.tag != _MAP_TAG:
                self.issues.append(YamlIssue(_position(node), f"unsupported YAML tag {node.tag}"))
                return None
            out: dict[str, Any] = {}
            for key_node, value_node in node.value:
                if not isinstance(key_node, ScalarNode) or key_node.tag not in _SCALAR_TAGS:
                    self.issues.append(YamlIssue(_position(key_node), "keys must be plain names"))
                    continue
                key = str(key_node.value)
                if key in out:
                    self.issues.append(YamlIssue(_position(key_node), f"duplicate key {key!r}"))
                    continue
                self.keys[(*path, key)] = _position(key_node)
                out[key] = self.convert(value_node, (*path, key))
            return out
        self.issues.append(YamlIssue(_position(node), "unsupported YAML node"))
        return None

    def _scalar(self, node: ScalarNode) -> Any:
        tag = node.tag
        if tag not in _SCALAR_TAGS:
            self.issues.append(YamlIssue(_position(node), f"unsupported YAML tag {tag}"))
            return None
        if tag.endswith(":int"):
            return self.constructor.construct_yaml_int(node)
        if tag.endswith(":float"):
            return self.constructor.construct_yaml_float(node)
        if tag.endswith(":bool"):
            return self.constructor.construct_yaml_bool(node)
        if tag.endswith(":null"):
            return None
        return str(node.value)


def parse_yaml(text: str) -> Document:
    """Parse one YAML document into plain data with positions.

    Raises:
        YamlError: with every issue found (syntax error, empty file, refused constructs).
    """
    try:
        root = yaml.compose(text, Loader=yaml.SafeLoader)
    except yaml.MarkedYAMLError as error:
        mark = error.problem_mark or error.context_mark
        position = Position(mark.line + 1, mark.column + 1) if mark else Position(1, 1)
        message = f"YAML syntax error: {error.problem or error.context}"
        raise YamlError([YamlIssue(position, message)]) from None
    except yaml.YAMLError as error:
        raise YamlError([YamlIssue(Position(1, 1), f"YAML error: {error}")]) from None
    if root is None:
        raise YamlError([YamlIssue(Position(1, 1), "the file is empty")])
    converter = _Converter()
    data = converter.convert(root, ())
    if converter.issues:
        unique = list(dict.fromkeys(converter.issues))
        raise YamlError(unique)
    if not isinstance(data, dict):
        raise YamlError([YamlIssue(_position(root), "a scenario must be a mapping of keys")])
    return Document(data, converter.values, converter.keys)
