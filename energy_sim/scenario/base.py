"""Scenario schema plumbing: strict models, YAML loading, one-line errors.

Every scenario section is either a pydantic model derived from
:class:`StrictModel` or a frozen stdlib dataclass that validates itself in
``__post_init__`` (raising :class:`~energy_sim.exceptions.ParameterError`); in
both cases unknown keys are rejected. :func:`format_validation_error` turns
pydantic's error list into one line that names the key path, the value and
what is allowed.
"""

from __future__ import annotations

import dataclasses
import typing
from pathlib import Path
from typing import Any

import pydantic
import yaml
from pydantic import BaseModel, ConfigDict

from energy_sim.exceptions import ScenarioError

#: pydantic config for stdlib dataclasses used as scenario sections.
STRICT_DATACLASS_CONFIG = ConfigDict(extra="forbid")


class StrictModel(BaseModel):
    """Immutable schema node that rejects unknown keys."""

    model_config = ConfigDict(extra="forbid", frozen=True, arbitrary_types_allowed=False)


def read_yaml(path: str | Path) -> dict[str, Any]:
    """Read a YAML mapping from ``path`` or raise :class:`ScenarioError`."""
    path = Path(path)
    if not path.is_file():
        raise ScenarioError(f"{path}: scenario file not found")
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise ScenarioError(f"{path}: malformed YAML{where}: {problem}") from None
    except UnicodeDecodeError as exc:
        raise ScenarioError(f"{path}: not a UTF-8 text file ({exc.reason})") from None
    if not isinstance(data, dict):
        raise ScenarioError(
            f"{path}: top level must be a mapping with a 'kind:' key, got {type(data).__name__}"
        )
    return data


def validate(model: type[BaseModel], data: dict[str, Any], source: str) -> Any:
    """Validate ``data`` against ``model``; raise one-line :class:`ScenarioError`."""
    try:
        return model.model_validate(data)
    except pydantic.ValidationError as exc:
        raise ScenarioError(f"{source}: {format_validation_error(exc, model)}") from None


def format_validation_error(exc: pydantic.ValidationError, model: type) -> str:
    """All errors of ``exc`` in one line: ``path = value: what is allowed``."""
    parts = []
    for err in exc.errors(include_url=False):
        loc = [p for p in err["loc"] if not _is_union_tag(p)]
        path = _dotted(loc)
        kind = err["type"]
        if kind in ("extra_forbidden", "unexpected_keyword_argument"):
            allowed = _allowed_keys(model, loc[:-1])
            hint = f"; allowed keys: {', '.join(allowed)}" if allowed else ""
            parts.append(f"{path}: unknown key{hint}")
        elif kind in ("missing", "missing_keyword_argument", "missing_argument"):
            if loc and isinstance(loc[-1], int):
                parts.append(f"{_dotted(loc[:-1])}: too few values (item {loc[-1]} is missing)")
            else:
                parts.append(f"{path}: required key is missing")
        elif kind == "value_error":
            msg = str(err["ctx"]["error"]) if "ctx" in err else err["msg"]
            parts.append(_merge_path(path, msg))
        else:
            value = err.get("input")
            msg = err["msg"][:1].lower() + err["msg"][1:]
            if kind == "float_parsing" and isinstance(value, str):
                msg += "; give a plain number in the unit the key names (SI)"
            parts.append(f"{path} = {_short(value)}: {msg}")
    return "; ".join(parts)


def _merge_path(path: str, msg: str) -> str:
    """Turn ``("axis", "R_ohm = -1: ...")`` into ``axis.R_ohm = -1: ...``."""
    head = msg.split(" ", 1)[0]
    if msg.startswith(f"{head} = ") and head.isidentifier():
        if path == head or path.endswith(f".{head}"):
            return f"{path[: len(path) - len(head)]}{msg}"
        return f"{path}.{msg}" if path else msg
    return f"{path}: {msg}" if path else msg


def _is_union_tag(part: Any) -> bool:
    # pydantic inserts the member type name (e.g. "float", "function-after[...]")
    # into the location of union members; they are not user keys.
    return isinstance(part, str) and ("[" in part or part in ("float", "int", "str", "bool"))


def _dotted(loc: list[Any]) -> str:
    out = ""
    for part in loc:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out or "<top level>"


def _short(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _allowed_keys(model: Any, loc: list[Any]) -> list[str]:
    """Field names of the schema node at ``loc`` below ``model`` (best effort)."""
    node = model
    for part in loc:
        node = _child_type(node, part)
        if node is None:
            return []
    return _field_names(node)


def _field_names(node: Any) -> list[str]:
    if isinstance(node, type) and issubclass(node, BaseModel):
        return list(node.model_fields)
    if dataclasses.is_dataclass(node):
        return [f.name for f in dataclasses.fields(node)]
    return []


def _child_type(node: Any, part: Any) -> Any:
    node = _unwrap(node)
    origin = typing.get_origin(node)
    if origin in (list, tuple) and isinstance(part, int):
        return _unwrap(typing.get_args(node)[0])
    if origin is dict:
        return _unwrap(typing.get_args(node)[1])
    hints: dict[str, Any] = {}
    if isinstance(node, type) and issubclass(node, BaseModel):
        hints = {k: f.annotation for k, f in node.model_fields.items()}
    elif dataclasses.is_dataclass(node):
        hints = typing.get_type_hints(node)
    return _unwrap(hints.get(part)) if part in hints else None


def _unwrap(tp: Any) -> Any:
    """Strip Optional/Annotated so that the structured type is left."""
    while True:
        origin = typing.get_origin(tp)
        if origin is typing.Annotated:
            tp = typing.get_args(tp)[0]
            continue
        if origin is typing.Union or str(origin) == "<class 'types.UnionType'>":
            args = [a for a in typing.get_args(tp) if a is not type(None)]
            structured = [a for a in args if _field_names(a) or typing.get_origin(a)]
            tp = structured[0] if structured else args[0]
            continue
        return tp
