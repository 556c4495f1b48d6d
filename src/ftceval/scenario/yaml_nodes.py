"""YAML to plain data with positions: ``yaml.compose`` (no object construction at all), then
our own conversion of the node tree, which refuses what a scenario file has no use for.

Refused, each with its line and column: duplicate keys, tags other than the core schema's
(``!!python/object`` and friends), aliases (a YAML bomb cannot expand), non-string keys,
scalars that are not what their tag says (``!!int abc``), integers beyond the float range,
and nesting deeper than :data:`MAX_NESTING` (the composer is recursive).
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
MAX_NESTING = 64
MAX_INT_DIGITS = 310  # every integer of a scenario becomes a float: 1.8e308 is the end


@dataclass(frozen=True)
class Position:
    line: int  # 1-based
    column: int  # 1-based


@dataclass(frozen=True)
class YamlIssue:
    position: Position
    message: str
    path: Path = ()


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


class _NestingError(yaml.MarkedYAMLError):
    """Raised by :class:`_BoundedLoader` before the recursive composer runs out of stack."""


class _BoundedLoader(yaml.SafeLoader):
    """The safe loader, composing at most :data:`MAX_NESTING` levels of collections."""

    _nesting = 0

    def compose_node(self, parent: Node | None, index: Any) -> Node | None:
        self._nesting += 1
        try:
            if self._nesting > MAX_NESTING:
                mark = self.peek_event().start_mark  # type: ignore[no-untyped-call]
                raise _NestingError(
                    problem=f"nested deeper than {MAX_NESTING} levels", problem_mark=mark
                )
            return super().compose_node(parent, index)
        finally:
            self._nesting -= 1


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
            return self._scalar(node, path)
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

    def _scalar(self, node: ScalarNode, path: Path) -> Any:
        tag = node.tag
        if tag not in _SCALAR_TAGS:
            self.issues.append(YamlIssue(_position(node), f"unsupported YAML tag {tag}"))
            return None
        if tag.endswith(":str"):
            return str(node.value)
        if tag.endswith(":null"):
            return None
        kind = tag.rsplit(":", 1)[1]
        if kind == "int" and sum(ch.isdigit() for ch in node.value) > MAX_INT_DIGITS:
            self.issues.append(
                YamlIssue(_position(node), "integer out of range (beyond 1e308)", path)
            )
            return None
        construct = {
            "int": self.constructor.construct_yaml_int,
            "float": self.constructor.construct_yaml_float,
            "bool": self.constructor.construct_yaml_bool,
        }[kind]
        try:
            value = construct(node)
            if kind == "int":
                float(value)  # an integer a float cannot hold is refused here, located
        except (ValueError, KeyError, OverflowError):
            shown = node.value if len(node.value) <= 40 else node.value[:40] + "..."
            message = f"not a valid YAML {kind}: {shown!r}"
            self.issues.append(YamlIssue(_position(node), message, path))
            return None
        return value


def parse_yaml(text: str) -> Document:
    """Parse one YAML document into plain data with positions.

    Raises:
        YamlError: with every issue found (syntax error, empty file, refused constructs).
    """
    try:
        root = yaml.compose(text, Loader=_BoundedLoader)
    except _NestingError as error:
        mark = error.problem_mark
        position = Position(mark.line + 1, mark.column + 1) if mark else Position(1, 1)
        raise YamlError([YamlIssue(position, f"YAML {error.problem}")]) from None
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
