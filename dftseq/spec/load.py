"""Load a task YAML safely into a validated :class:`TaskSpec`, with file:line errors.

YAML is read with ruamel.yaml's round-trip loader (YAML 1.2: ``1e-3`` is a number,
``on``/``NO`` are strings, no Python objects are ever constructed), which keeps the
position of every key so that an error names the file, the line and the key path.
"""

from __future__ import annotations

import difflib
import hashlib
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from pydantic import ValidationError
from ruamel.yaml import YAML
from ruamel.yaml.error import MarkedYAMLError, YAMLError
from ruamel.yaml.reader import ReaderError

from dftseq.errors import SpecError
from dftseq.spec import semantics
from dftseq.spec.binding import BindArgs
from dftseq.spec.bundled import resolve_task
from dftseq.spec.keys import allowed_keys
from dftseq.spec.limits import check_flow_depth, check_overridden, plain_tree, read_task_text
from dftseq.spec.locate import contains, locate
from dftseq.spec.model import UNION_TAGS, TaskSpec
from dftseq.spec.overrides import apply_overrides


@dataclass(frozen=True)
class LoadedTask:
    """A validated spec plus where it came from (for the run directory)."""

    spec: TaskSpec
    path: Path
    text: str
    overrides: list[str] = field(default_factory=list)

    @property
    def sha256(self) -> str:
        """Hash of the file text as read (before overrides)."""
        return hashlib.sha256(self.text.encode()).hexdigest()


def _yaml() -> YAML:
    """ruamel's round-trip loader (YAML 1.2, positions kept, duplicate keys refused)."""
    yaml = YAML(typ="rt")
    yaml.allow_duplicate_keys = False
    return yaml


def parse_yaml(text: str, filename: str) -> Any:
    """Parse YAML text (round-trip, positions kept); syntax errors become SpecError."""
    check_flow_depth(text, filename)
    try:
        _refuse_tags(text, filename)
        return _yaml().load(text)
    except MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        line = mark.line + 1 if mark else None
        col = mark.column + 1 if mark else None
        problem = (exc.problem or exc.context or "invalid YAML").strip()
        raise SpecError(f"invalid YAML: {problem}", file=filename, line=line, col=col) from None
    except ReaderError as exc:  # a control character: ruamel names its offset, not its line
        before = text[:exc.position]
        line, col = before.count("\n") + 1, len(before) - before.rfind("\n")
        problem = str(exc).splitlines()[0]  # without ruamel's second line (the offset)
        raise SpecError(f"invalid YAML: {problem}", file=filename, line=line, col=col) from None
    except YAMLError as exc:
        raise SpecError(f"invalid YAML: {exc}", file=filename) from None
    except RecursionError:
        raise SpecError("invalid YAML: nested too deeply", file=filename) from None


def _refuse_tags(text: str, filename: str) -> None:
    """A YAML tag on any node (``!!python/object``, ``!!float``, ``!custom``) is an error at
    its line, never silently applied or dropped: task files are plain data."""
    for event in _yaml().parse(text):
        tag = getattr(event, "tag", None)
        if tag:
            mark = event.start_mark
            shown = str(tag).replace("tag:yaml.org,2002:", "!!", 1)
            raise SpecError(f"invalid YAML: tag {shown} is not allowed",
                            hint="task files hold plain mappings, lists and scalars; remove "
                            "the tag", file=filename, line=mark.line + 1, col=mark.column + 1)


def load_task(path: str | Path, overrides: list[str] | None = None) -> LoadedTask:
    """Read, override and validate a task file; raise :class:`SpecError` on any problem.

    ``path`` is a file or the name of a bundled task (``pick_place``, see ``dftseq tasks``).
    """
    path = resolve_task(path)
    text = read_task_text(path)
    spec = spec_from_text(text, str(path), overrides or [])
    return LoadedTask(spec=spec, path=path, text=text, overrides=list(overrides or []))


def spec_from_text(text: str, filename: str, overrides: list[str] | None = None) -> TaskSpec:
    """Validate YAML text (plus ``--set`` overrides) into a TaskSpec."""
    doc = parse_yaml(text, filename)
    if not isinstance(doc, dict):
        raise SpecError("a task file must be a YAML mapping of keys to values", file=filename)
    data = apply_overrides(plain_tree(doc, filename), overrides or [])
    check_overridden(data, filename)
    overridden = {o.split("=", 1)[0].strip(): o for o in overrides or []}
    try:  # by alias only: `lambda_:` or `from_:` in a file is an unknown key
        spec = TaskSpec.model_validate(data, by_alias=True, by_name=False)
    except ValidationError as exc:
        raise _first_error(exc, doc, filename, overridden) from None
    for loc, message, hint in semantics.problems(spec):
        raise _located(loc, message, hint, doc, filename, overridden)
    return spec


def _located(
    loc: tuple[str | int, ...],
    message: str,
    hint: str | None,
    doc: Any,
    filename: str,
    overridden: dict[str, str],
) -> SpecError:
    """The error at key path ``loc``: blamed on the ``--set`` that wrote (or created) it,
    else on the file's line and column."""
    key = ".".join(str(p) for p in loc)
    for prefix, text in overridden.items():
        set_here = key == prefix or key.startswith(prefix + ".")
        set_below = prefix.startswith(key + ".") and not contains(doc, loc)
        if set_here or set_below:  # the override wrote this key, or created it
            return SpecError(message, hint=hint, file=f"--set {text}", key=key)
    line, col = locate(doc, loc)
    return SpecError(message, hint=hint, file=filename, line=line, col=col, key=key or None)


def _first_error(
    exc: ValidationError, doc: Any, filename: str, overridden: dict[str, str]
) -> SpecError:
    loc, message, hint = _explain(exc.errors()[0])
    return _located(loc, message, hint, doc, filename, overridden)


def _explain(err: Any) -> tuple[tuple[str | int, ...], str, str | None]:
    """Key path, message and hint of one pydantic error, in the words of a task file."""
    loc = tuple(p for p in err["loc"] if p not in UNION_TAGS)  # pydantic's union tags
    kind = err["type"]
    message = err["msg"]
    hint = None
    if kind == "extra_forbidden":
        message = "unknown key"
        allowed = allowed_keys(loc[:-1]) or (
            list(BindArgs.model_fields) if loc[:1] == ("behaviours",) else [])
        close = difflib.get_close_matches(str(loc[-1]), allowed, n=1)
        hint = f"did you mean '{close[0]}'?" if close else f"allowed keys: {', '.join(allowed)}"
    elif kind == "missing" and loc and isinstance(loc[-1], int):
        message = f"too few items: only {loc[-1]} given"  # the first missing index
        loc = loc[:-1]
    elif kind == "missing":
        message = "required key is missing"
    elif kind in {"model_type", "model_attributes_type", "dict_type"}:
        message = f"expected a mapping of keys to values (got {err.get('input')!r})"
    elif kind in {"tuple_type", "list_type"}:
        message = f"expected a list (got {err.get('input')!r})"
    elif kind == "value_error":  # a section's own check: its sentence, not the whole section
        message = str(err.get("ctx", {}).get("error", message))
    elif "input" in err:
        message = f"{message} (got {err['input']!r})"
    if kind == "literal_error" and isinstance(err.get("input"), str):
        choices = re.findall(r"'([^']*)'", str(err.get("ctx", {}).get("expected", "")))
        close = difflib.get_close_matches(err["input"], choices, n=1)
        hint = f"did you mean '{close[0]}'?" if close else None
    if kind == "string_pattern_mismatch":
        hint = "names are letters, digits and '_', and do not start with a digit"
    return loc, message, hint
