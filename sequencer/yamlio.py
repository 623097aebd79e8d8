"""YAML reading that keeps line numbers, and ``--set KEY=VALUE`` overrides.

:class:`LineLoader` is a ``yaml.SafeLoader`` that builds plain Python data
(dicts, lists, scalars) and records the 1-based line of every mapping key and
sequence item under its path, e.g. ``("stages", 2, "actions", 0, "nodes")``.

Limits (the tool may read scenarios it did not write, e.g. in a sweep
service), each refused with a ScenarioError naming the file:

- only regular files are read (:func:`read_input`): a FIFO, a device such as
  ``/dev/zero`` or a directory is refused before anything is read;
- at most ``MAX_INPUT_BYTES`` (1 MiB) per file: the bundled scenarios are
  under 13 kB; large geometry belongs in a CSV, JSON or .3dm file;
- at most ``MAX_ALIASES`` (1000) alias uses (``*name``) and
  ``MAX_NODES`` (200,000) values after expanding them, so a YAML alias
  bomb (a few hundred bytes naming each level nine times) is refused
  before it is built;
- nesting at most ``MAX_DEPTH`` (64) mappings/lists deep;
- no recursive alias (``&r [1, *r]``, a value that contains itself).
"""

from __future__ import annotations

import os
import stat
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import re

import yaml

from .errors import Issue, ScenarioError, suggest

Path_ = tuple

MAX_INPUT_BYTES = 1 << 20
MAX_ALIASES = 1000
MAX_NODES = 200_000
MAX_DEPTH = 64
MAX_INT_DIGITS = 1000


class LimitError(yaml.MarkedYAMLError):
    """A document beyond one of the limits (alias count, expanded size, nesting depth)."""


def read_input(path: str | Path, source: str, what: str = "scenario") -> str:
    """The UTF-8 text of a regular file of at most MAX_INPUT_BYTES; anything else is a ScenarioError."""
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))  # a FIFO must not block the open
    except OSError as e:
        raise ScenarioError([Issue(source, None, "", f"cannot read: {e.strerror or e}")]) from None
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            kind = ("a directory" if stat.S_ISDIR(st.st_mode) else "a FIFO" if stat.S_ISFIFO(st.st_mode)
                    else "a device" if stat.S_ISCHR(st.st_mode) or stat.S_ISBLK(st.st_mode) else "not a file")
            raise ScenarioError([Issue(source, None, "", f"cannot read: {kind}, not a regular {what} file")])
        if st.st_size > MAX_INPUT_BYTES:
            raise ScenarioError([Issue(source, None, "", f"the file is {st.st_size} bytes, larger than the limit "
                                                         f"of {MAX_INPUT_BYTES} bytes for a {what} file")])
        with os.fdopen(fd, "rb", closefd=True) as fh:
            fd = -1
            data = fh.read(MAX_INPUT_BYTES + 1)
    finally:
        if fd >= 0:
            os.close(fd)
    if len(data) > MAX_INPUT_BYTES:  # grew while being read
        raise ScenarioError([Issue(source, None, "", f"larger than the limit of {MAX_INPUT_BYTES} bytes "
                                                     f"for a {what} file")])
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise ScenarioError([Issue(source, None, "", f"cannot read: not UTF-8 text ({e})")]) from None


class LineLoader(yaml.SafeLoader):
    """SafeLoader that also returns ``{path: line}`` for every key and item.

    Booleans are YAML 1.2's ``true``/``false`` only: ``on``, ``off``, ``yes``
    and ``no`` stay strings (so ``on: false`` is a key named "on"). Aliases,
    expanded size and nesting depth are limited (see the module docstring).
    """

    _depth = 0
    _aliases = 0
    _nodes = 0

    def compose_node(self, parent, index):
        if self.check_event(yaml.AliasEvent):
            self._aliases += 1
            if self._aliases > MAX_ALIASES:
                raise LimitError(None, None, f"more than {MAX_ALIASES} aliases (*name)", self.peek_event().start_mark)
            return super().compose_node(parent, index)
        self._depth += 1
        try:
            if self._depth > MAX_DEPTH:
                raise LimitError(None, None, f"nested more than {MAX_DEPTH} levels deep",
                                 self.peek_event().start_mark)
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1

    def _count(self, node) -> None:
        self._nodes += 1
        if self._nodes > MAX_NODES:
            raise LimitError(None, None, f"more than {MAX_NODES} values once aliases are expanded "
                                         "(an alias bomb?)", node.start_mark)

    def load_with_lines(self) -> tuple[Any, dict[Path_, int]]:
        self._open: set[int] = set()
        try:
            node = self.get_single_node()
        finally:
            self.dispose()
        lines: dict[Path_, int] = {}
        if node is None:
            return None, lines
        lines[()] = node.start_mark.line + 1
        return self._walk(node, (), lines), lines

    def _walk(self, node, path: Path_, lines: dict) -> Any:
        self._count(node)
        if isinstance(node, (yaml.MappingNode, yaml.SequenceNode)):
            if id(node) in self._open:  # an alias inside its own anchor (&r [1, *r]): an infinite value
                raise LimitError(None, None, "a recursive alias (an anchor used inside its own value)",
                                 node.start_mark)
            self._open.add(id(node))
            try:
                return self._walk_collection(node, path, lines)
            finally:
                self._open.discard(id(node))
        return self.construct_object(node, deep=True)

    def _walk_collection(self, node, path: Path_, lines: dict) -> Any:
        if isinstance(node, yaml.MappingNode):
            own = sum(1 for k, _ in node.value if k.tag != "tag:yaml.org,2002:merge")
            self.flatten_mapping(node)  # merge keys (<<: *anchor): the merged pairs first, then the mapping's own
            merged = len(node.value) - own
            out: dict = {}
            inherited: set = set()
            for k, (key_node, value_node) in enumerate(node.value):
                key = self.construct_object(key_node, deep=True)
                if isinstance(key, (list, dict)):
                    raise yaml.constructor.ConstructorError(None, None, "a mapping key must be a scalar",
                                                            key_node.start_mark)
                if k < merged or key in inherited:
                    # merged pairs come in reverse order of the merge list (PyYAML's flatten_mapping), so a
                    # later pair overrides: the first mapping listed wins, and the mapping's own keys win
                    out.pop(key, None)
                    if k < merged:
                        inherited.add(key)
                    else:
                        inherited.discard(key)
                if key in out:
                    raise yaml.constructor.ConstructorError(
                        None, None, f"duplicate key {key!r} (first given on line {lines[path + (key,)]})",
                        key_node.start_mark)
                lines[path + (key,)] = key_node.start_mark.line + 1
                out[key] = self._walk(value_node, path + (key,), lines)
            return out
        if isinstance(node, yaml.SequenceNode):
            out_l = []
            for i, item in enumerate(node.value):
                lines[path + (i,)] = item.start_mark.line + 1
                out_l.append(self._walk(item, path + (i,), lines))
            return out_l
        raise TypeError(node)  # pragma: no cover - only collections come here


def _construct_int(loader: LineLoader, node):
    """YAML's int, refusing a literal of more than MAX_INT_DIGITS digits (Python refuses to convert more than
    4300, with a ValueError; any beyond 309 are too large for a float anyway)."""
    digits = sum(c.isdigit() for c in str(node.value))
    if digits > MAX_INT_DIGITS:
        raise LimitError(None, None, f"an integer of {digits} digits (more than {MAX_INT_DIGITS})", node.start_mark)
    return yaml.SafeLoader.construct_yaml_int(loader, node)


LineLoader.add_constructor("tag:yaml.org,2002:int", _construct_int)

LineLoader.yaml_implicit_resolvers = {
    k: [(tag, rx) for tag, rx in v if tag != "tag:yaml.org,2002:bool"]
    for k, v in yaml.SafeLoader.yaml_implicit_resolvers.copy().items()
}
LineLoader.add_implicit_resolver("tag:yaml.org,2002:bool", re.compile(r"^(?:true|True|TRUE|false|False|FALSE)$"),
                                 list("tTfF"))


def parse_value(text: str) -> Any:
    """One YAML value with the same rules as the scenario file (for --set VALUE)."""
    value, _ = LineLoader(text).load_with_lines()
    return value


def load_yaml(text: str, source: str) -> tuple[Any, dict[Path_, int]]:
    """Parse YAML text; a syntax error becomes a ScenarioError naming the line."""
    try:
        return LineLoader(text).load_with_lines()
    except LimitError as e:
        mark = e.problem_mark
        raise ScenarioError([Issue(source, mark.line + 1 if mark is not None else None, "",
                                   f"refused: {e.problem}")]) from None
    except yaml.MarkedYAMLError as e:
        mark = e.problem_mark or e.context_mark
        line = mark.line + 1 if mark is not None else None
        msg = " ".join(str(p) for p in (e.context, e.problem) if p) or str(e)
        raise ScenarioError([Issue(source, line, "", f"malformed YAML: {msg}")]) from None
    except yaml.YAMLError as e:
        raise ScenarioError([Issue(source, None, "", f"malformed YAML: {e}")]) from None


@dataclass
class Overrides:
    """Paths changed by ``--set``: ``{path: "--set a.b=1"}``."""

    by_path: dict[Path_, str] = field(default_factory=dict)

    def origin(self, path: Path_) -> str | None:
        """The --set argument that produced ``path`` or one of its parents."""
        for k in range(len(path), -1, -1):
            arg = self.by_path.get(tuple(path[:k]))
            if arg is not None:
                return arg
        return None


def _key(container: Any, part: str):
    if isinstance(container, list):
        try:
            return int(part)
        except ValueError:
            return None
    return part


def _named_item(items: list, part: str, label: str, where: str) -> int:
    """The index of the one item of ``items`` (mappings) whose ``name`` is ``part``: ``stages.bend`` is the
    stage named bend. ScenarioError when none is (listing the names) or several are."""
    names = [str(it["name"]) for it in items if isinstance(it, dict) and "name" in it]
    hits = [j for j, it in enumerate(items) if isinstance(it, dict) and str(it.get("name")) == part]
    if len(hits) == 1:
        return hits[0]
    if hits:
        msg = f"{len(hits)} items are named {part!r} (items {', '.join(map(str, hits))}): give the index"
    elif names:
        shown = ", ".join(repr(n) for n in names[:12]) + (", ..." if len(names) > 12 else "")
        msg = (f"no item {part!r}{suggest(part, names)} (the list has {len(items)} items; give an index 0.."
               f"{len(items) - 1} or a name: {shown})")
    else:
        msg = f"no item {part} (the list has {len(items)} items)"
    raise ScenarioError([Issue(label, None, where, msg)])


def apply_overrides(data: Any, assignments: list[str], source: str) -> tuple[Any, Overrides]:
    """Apply ``KEY=VALUE`` assignments (dotted paths, VALUE parsed as YAML) to ``data`` in place.

    A list item is addressed by its index (``stages.1``, ``-1`` the last) or, in a list of named mappings,
    by its name (``stages.bend``, ``geometry.rods.e1``)."""
    ov = Overrides()
    for arg in assignments:
        label = f"--set {arg}"
        if "=" not in arg:
            raise ScenarioError([Issue(label, None, "", "expected KEY=VALUE, e.g. geometry.rods.0.segments=16")])
        key, text = arg.split("=", 1)
        parts = [p for p in key.strip().split(".") if p]
        if not parts:
            raise ScenarioError([Issue(label, None, "", "empty KEY")])
        try:
            value = parse_value(text) if text.strip() else ""
        except yaml.YAMLError as e:
            raise ScenarioError([Issue(label, None, key, f"VALUE is not valid YAML: {e}")]) from None
        node = data
        path: list = []
        for i, part in enumerate(parts):
            k = _key(node, part)
            last = i == len(parts) - 1
            if isinstance(node, list):
                if k is None:
                    k = _named_item(node, part, label, ".".join(parts[: i + 1]))
                if not -len(node) <= k < len(node):
                    raise ScenarioError([Issue(label, None, ".".join(parts[: i + 1]),
                                               f"no item {part} (the list has {len(node)} items)")])
                k = k % len(node)
            elif not isinstance(node, dict):
                raise ScenarioError([Issue(label, None, ".".join(parts[:i]), "is not a mapping or a list")])
            path.append(k)
            if last:
                node[k] = value
            else:
                if isinstance(node, dict) and k not in node:
                    node[k] = {}
                node = node[k]
        ov.by_path[tuple(path)] = label
    return data, ov
