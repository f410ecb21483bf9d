"""Scene files read as YAML whose mappings and sequences remember their source lines.

PyYAML's SafeLoader, with each mapping a LineDict (its line and each key's line) and
each sequence a LineList, so validation can name the line of any value it rejects.
"""

from __future__ import annotations

import os
import re
import stat

import yaml

from cg4render.errors import UserError

MAX_SCENE_BYTES = 16 * 1024 * 1024


class LineDict(dict):
    """A YAML mapping that remembers its own line and the line of each key (1-based)."""

    line: int = 0
    key_lines: dict


class LineList(list):
    """A YAML sequence that remembers its own line and the line of each item (1-based)."""

    line: int = 0
    item_lines: list


# YAML nodes a scene may hold, counted with every alias expanded (what walking the
# tree visits): real scenes have hundreds; a 464-byte alias bomb expands to 10^9
MAX_SCENE_NODES = 100_000
# the most digits an integer may have: 10^308 is near float64's largest, 1.8e308
MAX_INT_DIGITS = 308


class _LineLoader(yaml.SafeLoader):
    """SafeLoader whose mappings and sequences carry their source lines.

    The composer counts nodes as it reads them and the document's expanded size (each
    alias counted as the whole tree it names) is checked before anything is built, so
    neither a long list nor an alias bomb costs more than MAX_SCENE_NODES nodes.
    """

    nodes_read = 0

    def compose_node(self, parent, index):
        self.nodes_read += 1
        if self.nodes_read > MAX_SCENE_NODES:
            raise yaml.composer.ComposerError(
                None, None, f"more than {MAX_SCENE_NODES} YAML nodes", self.peek_event().start_mark)
        return super().compose_node(parent, index)

    def construct_yaml_int(self, node):
        """An integer, refused past float range: every scene number becomes a float
        (and Python refuses to read integers of over 4300 digits at all)."""
        digits = len(str(node.value).lstrip("+-").replace("_", ""))
        if digits > MAX_INT_DIGITS:
            raise yaml.constructor.ConstructorError(
                None, None, f"an integer of {digits} digits (numbers stop near 1.8e308)",
                node.start_mark)
        return super().construct_yaml_int(node)

    def get_single_node(self):
        node = super().get_single_node()
        if node is not None and expanded_size(node) > MAX_SCENE_NODES:
            raise yaml.composer.ComposerError(
                None, None, f"aliases expand to more than {MAX_SCENE_NODES} YAML nodes",
                node.start_mark)
        return node

    def construct_mapping(self, node, deep=False):
        if not isinstance(node, yaml.MappingNode):
            raise yaml.constructor.ConstructorError(
                None, None, f"expected a mapping, found {node.id}", node.start_mark)
        own = sum(k.tag != "tag:yaml.org,2002:merge" for k, _ in node.value)
        self.flatten_mapping(node)
        merged = len(node.value) - own     # pairs from `<<: *anchor` come first
        own_keys = set()
        result = LineDict()
        result.line = node.start_mark.line + 1
        result.key_lines = {}
        for index, (key_node, value_node) in enumerate(node.value):
            key = self.construct_object(key_node, deep=True)
            try:
                hash(key)
            except TypeError:
                raise yaml.constructor.ConstructorError(
                    None, None, "a mapping key must be a plain value",
                    key_node.start_mark) from None
            if index >= merged and key in own_keys:  # PyYAML keeps the last silently
                raise yaml.constructor.ConstructorError(
                    None, None, f"duplicate key '{key}' (first given on line "
                    f"{result.key_lines[key]})", key_node.start_mark)
            if index >= merged:
                own_keys.add(key)
            result[key] = self.construct_object(value_node, deep=True)
            result.key_lines[key] = key_node.start_mark.line + 1
        return result

    def construct_sequence(self, node, deep=False):
        result = LineList(self.construct_object(child, deep=True) for child in node.value)
        result.line = node.start_mark.line + 1
        result.item_lines = [child.start_mark.line + 1 for child in node.value]
        return result


_LineLoader.add_constructor("tag:yaml.org,2002:map", _LineLoader.construct_mapping)
_LineLoader.add_constructor("tag:yaml.org,2002:seq", _LineLoader.construct_sequence)
_LineLoader.add_constructor("tag:yaml.org,2002:int", _LineLoader.construct_yaml_int)
# YAML 1.1 (PyYAML) reads 1e-6, 1.0e7 and 2E5 as strings: its float pattern wants a dot
# and a signed exponent. Scenes are full of such numbers, so read them as YAML 1.2 does.
_LineLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$"),
    list("-+.0123456789"))


def expanded_size(root) -> int:
    """Nodes in the tree under `root` with every alias expanded, counted up to just over
    MAX_SCENE_NODES (shared nodes are sized once, so the count is linear in the file);
    a tree that holds itself (`&a [*a]`) is infinite."""
    size: dict[int, int] = {}
    open_nodes: set[int] = set()      # entered, children not yet sized: an ancestor
    stack = [(root, False)]
    while stack:
        node, children_done = stack.pop()
        if id(node) in size:
            continue
        if not children_done and id(node) in open_nodes:
            return MAX_SCENE_NODES + 1    # an alias to one of its own ancestors
        children = [c for pair in node.value for c in pair] if isinstance(
            node, yaml.MappingNode) else node.value if isinstance(node, yaml.SequenceNode) \
            else []
        if children_done:
            size[id(node)] = min(1 + sum(size.get(id(c), MAX_SCENE_NODES + 1)
                                         for c in children), MAX_SCENE_NODES + 1)
            open_nodes.discard(id(node))
            continue
        open_nodes.add(id(node))
        stack.append((node, True))
        stack.extend((c, False) for c in children if id(c) not in size)
    return size[id(root)]


def yaml_value(text: str):
    """A YAML value read with the scene's rules (numbers such as 1e6, node and integer
    limits); raises yaml.YAMLError or RecursionError as yaml.load does."""
    return yaml.load(text, Loader=_LineLoader)  # noqa: S506 (a SafeLoader subclass)


def parse_yaml(text: str, path: str):
    """Parse YAML text into LineDict / LineList values; errors name file and line."""
    try:
        return yaml.load(text, Loader=_LineLoader)  # noqa: S506 (a SafeLoader subclass)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        line = mark.line + 1 if mark is not None else None
        problem = exc.problem or exc.context or "malformed YAML"
        raise UserError(f"invalid YAML: {problem}", path, line) from None
    except yaml.YAMLError as exc:
        raise UserError(f"invalid YAML: {exc}", path) from None
    except RecursionError:
        raise UserError("invalid YAML: nested too deeply", path) from None


def read_scene_file(path: str | os.PathLike) -> bytes:
    """The bytes of a scene file; a folder, a FIFO or device, a missing, unreadable or
    oversized file is a UserError naming it.

    The file is opened without blocking (a FIFO with no writer would wait forever),
    must be a regular file, and at most MAX_SCENE_BYTES + 1 bytes are read, whatever
    its size claims (/proc files say 0).
    """
    path = os.fspath(path)
    try:
        if os.path.isdir(path):
            raise UserError("is a folder, not a scene file", path)
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
        with open(fd, "rb") as fh:
            if not stat.S_ISREG(os.fstat(fd).st_mode):
                raise UserError("not a regular file (a FIFO, socket or device)", path)
            size = os.fstat(fd).st_size
            if size > MAX_SCENE_BYTES:
                raise UserError(f"scene file too large ({size} bytes; the limit is "
                                f"{MAX_SCENE_BYTES})", path)
            raw = fh.read(MAX_SCENE_BYTES + 1)
        if len(raw) > MAX_SCENE_BYTES:
            raise UserError(f"scene file too large (over the limit of {MAX_SCENE_BYTES} "
                            "bytes)", path)
    except FileNotFoundError:
        raise UserError("scene file not found", path) from None
    except PermissionError:
        raise UserError("scene file not readable (permission denied)", path) from None
    except OSError as exc:
        raise UserError(f"cannot read scene file: {exc.strerror or exc}", path) from None
    return raw


def document_from_bytes(raw: bytes, path: str):
    """Decode and parse a scene file's bytes into LineDict / LineList values."""
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = raw[:exc.start].count(b"\n") + 1
        raise UserError("not a text file (invalid UTF-8)", path, line) from None
    if "\x00" in text:
        raise UserError("not a text file (contains NUL bytes)", path,
                        text[:text.index("\x00")].count("\n") + 1)
    return parse_yaml(text, path)
