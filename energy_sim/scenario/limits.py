"""The documented limits of every numeric scenario key (docs/limits.md is generated from here).

Each numeric key of each scenario kind gets its rule from, in this order: the
``LIMITS`` of the parameter dataclass it belongs to (:class:`energy_sim.checks.Limit`),
the pydantic ``Field`` bounds of its schema (``ge``/``gt``/``le``/``lt``). Every
number of a scenario file is also refused beyond ±:data:`MAX_MAGNITUDE` before
validation (:func:`energy_sim.scenario.base.check_magnitudes`), and NaN always.
``scripts/update_limits_doc.py`` writes docs/limits.md; a test keeps it current
and checks that each documented bound is enforced.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import types
import typing
from typing import Any, NamedTuple

import annotated_types
from pydantic import BaseModel
from pydantic.fields import FieldInfo

from energy_sim.checks import Limit, number

#: Largest magnitude of any number in a scenario file (a backstop: no physical
#: quantity of these models comes near it; the per-key limits are far tighter).
MAX_MAGNITUDE = 1e15


class KeyLimit(NamedTuple):
    """One numeric key: dotted path (``[]`` for list items / mapping values) and its range."""

    key: str
    low: float | None  #: None: no bound of its own on this side
    high: float | None
    low_open: bool
    high_open: bool
    unit: str
    source: str  #: the dataclass or schema that enforces it

    @property
    def rule(self) -> str:
        """The range as the error messages state it ("" if the key has none of its own)."""
        unit = f" {self.unit}" if self.unit else ""
        lo, hi = self.low, self.high
        if lo is None and hi is None:
            return ""
        if lo is not None and hi is not None and not self.low_open and not self.high_open:
            if math.isinf(hi):
                return f"must be >= {number(lo)} (.inf allowed){unit}"
            return f"must be in [{number(lo)}, {number(hi)}]{unit}"
        parts = []
        if lo is not None:
            parts.append(f"{'>' if self.low_open else '>='} {number(lo)}")
        if hi is not None and not math.isinf(hi):
            parts.append(f"{'<' if self.high_open else '<='} {number(hi)}")
        text = "must be " + " and ".join(parts)
        return text + (" (.inf allowed)" if hi is not None and math.isinf(hi) else "") + unit


def key_limits(model: type[BaseModel]) -> list[KeyLimit]:
    """Every numeric key of a scenario schema with its documented rule, in schema order."""
    out: list[KeyLimit] = []
    _walk(model, "", None, out, set())
    seen, unique = set(), []
    for k in out:
        if k.key not in seen:
            seen.add(k.key)
            unique.append(k)
    return unique


@functools.cache
def key_rules(model: type[BaseModel]) -> dict[str, str]:
    """{key: rule} of :func:`key_limits` (cached per schema)."""
    return {k.key: k.rule for k in key_limits(model)}


def _walk(tp: Any, key: str, rule: tuple | None, out: list, stack: set) -> None:
    origin = typing.get_origin(tp)
    if origin in (typing.Union, types.UnionType):
        for arg in typing.get_args(tp):
            if arg is not type(None):
                _walk(arg, key, rule, out, stack)
        return
    if origin is typing.Annotated:
        base, *meta = typing.get_args(tp)
        _walk(base, key, _metadata_rule(meta, "schema") or rule, out, stack)
        return
    if origin in (list, tuple, dict):
        args = [a for a in typing.get_args(tp) if a is not Ellipsis]
        for arg in args[1:] if origin is dict else args:
            _walk(arg, key if origin is tuple and rule else f"{key}[]", rule, out, stack)
        return
    if isinstance(tp, type) and tp in stack:
        return
    if isinstance(tp, type) and issubclass(tp, BaseModel):
        limits = getattr(tp, "LIMITS", {})  # keys checked by validators, documented here
        for name, f in tp.model_fields.items():
            own = _metadata_rule(f.metadata, tp.__name__)
            if own is None and name in limits:
                own = _from_limit(limits[name], tp.__name__)
            _walk(f.annotation, _join(key, name), own, out, stack | {tp})
        return
    if isinstance(tp, type) and dataclasses.is_dataclass(tp):
        limits: dict[str, Limit] = getattr(tp, "LIMITS", {})
        hints = typing.get_type_hints(tp)
        for f in dataclasses.fields(tp):
            if not f.init:
                continue
            lim = limits.get(f.name)
            own = _from_limit(lim, tp.__name__) if lim is not None else None
            _walk(hints[f.name], _join(key, f.name), own, out, stack | {tp})
        return
    if tp in (float, int):
        if rule is None:
            out.append(KeyLimit(key, None, None, False, False, "", ""))
            return
        lo, hi, lo_open, hi_open, unit, source = rule
        out.append(KeyLimit(key, lo, hi, lo_open, hi_open, unit or _unit_of(key), source))


#: Units named by key suffixes (SI units in the names, docs/architecture.md).
_SUFFIX_UNITS = {
    "_m": "m",
    "_s": "s",
    "_kg": "kg",
    "_deg": "deg",
    "_W": "W",
    "_J": "J",
    "_kJ": "kJ",
    "_pct": "%",
    "_hz": "Hz",
    "_rad": "rad",
}


def _unit_of(key: str) -> str:
    """The unit a key's name carries (``clearance_m`` -> m), "" if none."""
    leaf = key.replace("[]", "").rsplit(".", 1)[-1]
    for suffix, unit in _SUFFIX_UNITS.items():
        if leaf.endswith(suffix):
            return unit
    return ""


def _join(key: str, name: str) -> str:
    return f"{key}.{name}" if key else name


def _from_limit(lim: Limit, source: str) -> tuple:
    return (lim.low, lim.high, lim.low_open, False, lim.unit, source)


def _metadata_rule(meta: list, source: str) -> tuple | None:
    lo = hi = None
    lo_open = hi_open = False
    meta = [x for m in meta for x in (m.metadata if isinstance(m, FieldInfo) else [m])]
    for m in meta:
        if isinstance(m, annotated_types.Ge):
            lo = m.ge
        elif isinstance(m, annotated_types.Gt):
            lo, lo_open = m.gt, True
        elif isinstance(m, annotated_types.Le):
            hi = m.le
        elif isinstance(m, annotated_types.Lt):
            hi, hi_open = m.lt, True
        elif isinstance(m, annotated_types.Interval):
            if m.ge is not None:
                lo = m.ge
            if m.gt is not None:
                lo, lo_open = m.gt, True
            if m.le is not None:
                hi = m.le
            if m.lt is not None:
                hi, hi_open = m.lt, True
    if lo is None and hi is None:
        return None
    return (lo, hi, lo_open, hi_open, "", source)


def is_finite_number(x: Any) -> bool:
    return isinstance(x, int | float) and not isinstance(x, bool) and math.isfinite(x)
