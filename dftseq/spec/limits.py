"""Limits on task input: file size, nesting depth, node count (after alias expansion).

A task file is small. These limits make every hostile input fail fast with one
:class:`SpecError` instead of hanging or exhausting memory: a YAML alias bomb (anchors
that each repeat the one before, exponentially many nodes from a few hundred bytes), a
deeply nested document, ``/dev/zero`` given as the task file.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from dftseq.errors import SpecError

MAX_FILE_BYTES = 1 << 20  # 1 MiB; the shipped tasks are < 10 kB
MAX_DEPTH = 32  # nesting of mappings and lists; the schema needs 5
MAX_NODES = 100_000  # scalars and containers, each alias counted as a full copy


def read_task_text(path: Path) -> str:
    """The text of a task file, refusing anything larger than ``MAX_FILE_BYTES``."""
    try:
        with open(path, "rb") as fh:
            data = fh.read(MAX_FILE_BYTES + 1)
    except FileNotFoundError:
        raise SpecError(f"task file not found: {path}", hint="check the path") from None
    except OSError as exc:
        raise SpecError(f"cannot read task file {path}: {exc.strerror or exc}") from None
    if len(data) > MAX_FILE_BYTES:
        raise SpecError(f"task file {path} is larger than {MAX_FILE_BYTES // 1024} KiB",
                        hint="a task file is a short YAML mapping") from None
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise SpecError(f"cannot read task file {path}: not UTF-8 text ({exc.reason} at "
                        f"byte {exc.start})") from None


def check_flow_depth(text: str, filename: str) -> None:
    """Refuse flow collections (``[``, ``{``) nested deeper than ``MAX_DEPTH`` before the
    YAML parser sees them (its cost grows with the square of the depth).

    A light scan: brackets inside quoted scalars and comments do not count.
    """
    depth, quote, prev = 0, "", "\n"
    line, col = 1, 0
    i, n = 0, len(text)
    while i < n:
        ch = text[i]
        col += 1
        if ch == "\n":
            line, col = line + 1, 0
            if quote == "#":
                quote = ""
        if quote:
            if quote == '"' and ch == "\\":
                i += 2
                col += 1
                continue
            if ch == quote and quote != "#":
                quote = ""
        elif ch == "#" and (i == 0 or text[i - 1] in " \t\n"):  # YAML: after a blank
            quote = "#"
        elif ch in "'\"" and prev in " \t\n:,[{-?":
            quote = ch
        elif ch in "[{":
            depth += 1
            if depth > MAX_DEPTH:
                raise SpecError(f"nested deeper than {MAX_DEPTH} levels", file=filename,
                                line=line, col=col)
        elif ch in "]}":
            depth = max(0, depth - 1)
        if not ch.isspace() or ch == "\n":
            prev = ch
        i += 1


class _Budget:
    def __init__(self, filename: str):
        self.filename = filename
        self.nodes = 0

    def spend(self, depth: int, where: tuple[int | None, int | None]) -> None:
        self.nodes += 1
        if self.nodes > MAX_NODES:
            raise SpecError(f"more than {MAX_NODES:,} values (aliases expanded)",
                            hint="an alias (*name) repeats its anchor's whole content",
                            file=self.filename, line=where[0], col=where[1])
        if depth > MAX_DEPTH:
            raise SpecError(f"nested deeper than {MAX_DEPTH} levels", file=self.filename,
                            line=where[0], col=where[1])


def _pos(lc: Any, getter: str, key: Any) -> tuple[int | None, int | None]:
    try:
        line, col = getattr(lc, getter)(key)
        return line + 1, col + 1
    except (AttributeError, KeyError, IndexError, TypeError):
        return None, None


def plain_tree(doc: Any, filename: str) -> Any:
    """``doc`` (ruamel round-trip) as plain dicts, lists and scalars, within the limits.

    Keys must be strings and values YAML's plain types (mapping, list, string, number,
    boolean, null): a ``!!set``, a timestamp or a non-string key is an error at its line.
    """
    return _plain(doc, 0, (1, 1), _Budget(filename))


def _plain(node: Any, depth: int, where: tuple[int | None, int | None], budget: _Budget) -> Any:
    budget.spend(depth, where)
    lc = getattr(node, "lc", None)
    _refuse_tag(node, where, budget.filename)
    if isinstance(node, dict):
        out: dict[str, Any] = {}
        for key, value in node.items():
            pos = _pos(lc, "key", key) if lc is not None else where
            if not isinstance(key, str):
                raise SpecError(f"keys must be strings (got {type(key).__name__} {key!r})",
                                hint="quote the key", file=budget.filename, line=pos[0],
                                col=pos[1])
            value_pos = _pos(lc, "value", key) if lc is not None else pos
            out[str(key)] = _plain(value, depth + 1, value_pos[0] and value_pos or pos, budget)
        return out
    if isinstance(node, list):
        return [_plain(v, depth + 1, (_pos(lc, "item", i) if lc is not None else where), budget)
                for i, v in enumerate(node)]
    if node is None or isinstance(node, bool):
        return node
    if isinstance(node, int):
        return int(node)
    if isinstance(node, float):
        return float(node)
    if isinstance(node, str):
        return str(node)
    raise SpecError(f"unsupported YAML value of type {type(node).__name__}",
                    hint="values are mappings, lists, strings, numbers, booleans or null",
                    file=budget.filename, line=where[0], col=where[1])


def _tag_of(node: Any) -> str | None:
    """The explicit YAML tag of a ruamel round-trip node (``!!python/object``...), if any."""
    tag = getattr(node, "tag", None)
    value = getattr(tag, "value", tag)
    if not isinstance(value, str) or not value:
        return None
    return value.replace("tag:yaml.org,2002:", "!!", 1)


def _refuse_tag(node: Any, where: tuple[int | None, int | None], filename: str) -> None:
    """A tag on any node (the root mapping included) is an error, never silently dropped."""
    if not isinstance(node, dict | list):
        return  # tagged scalars are ruamel's TaggedScalar: an unsupported value below
    tag = _tag_of(node)
    if tag is not None:
        raise SpecError(f"invalid YAML: tag {tag} is not allowed",
                        hint="task files hold plain mappings, lists and scalars; remove the "
                        "tag", file=filename, line=where[0], col=where[1])


def check_overridden(data: Any, filename: str) -> None:
    """The same limits on the document after ``--set`` overrides (values may be lists)."""
    _count(data, 0, _Budget(filename))


def _count(node: Any, depth: int, budget: _Budget) -> None:
    budget.spend(depth, (None, None))
    children = node.values() if isinstance(node, dict) else node if isinstance(node, list) else ()
    for child in children:
        _count(child, depth + 1, budget)
