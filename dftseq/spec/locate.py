"""Map a key path in a ruamel round-trip document to its ``line:col`` (1-based)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any


def locate(doc: Any, path: Sequence[str | int]) -> tuple[int | None, int | None]:
    """Position of the deepest existing element along ``path`` (key for mappings).

    Returns ``(None, None)`` when even the first element is missing or the document
    carries no position information (e.g. it came from ``--set``).
    """
    line: int | None = None
    col: int | None = None
    node = doc
    for part in path:
        lc = getattr(node, "lc", None)
        if lc is None:
            break
        try:
            if isinstance(part, int) and isinstance(node, list):
                line, col = lc.item(part)
                node = node[part]
            elif isinstance(node, dict) and part in node:
                line, col = lc.key(part)
                node = node[part]
            else:
                break
        except (KeyError, IndexError, TypeError):
            break
    if line is None:
        return None, None
    return line + 1, (col or 0) + 1


def contains(doc: Any, path: Sequence[str | int]) -> bool:
    """Whether the document itself holds an element at ``path``."""
    node = doc
    for part in path:
        in_list = isinstance(node, list) and isinstance(part, int) and 0 <= part < len(node)
        if not (in_list or (isinstance(node, dict) and part in node)):
            return False
        node = node[part]
    return True


def to_plain(node: Any) -> Any:
    """Convert ruamel's commented containers and scalars to plain Python objects."""
    if isinstance(node, dict):
        return {str(k): to_plain(v) for k, v in node.items()}
    if isinstance(node, list | tuple):
        return [to_plain(v) for v in node]
    if isinstance(node, bool) or node is None:
        return node
    if isinstance(node, int):
        return int(node)
    if isinstance(node, float):
        return float(node)
    if isinstance(node, str):
        return str(node)
    return node
