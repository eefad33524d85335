"""Named, documented, range-checked parameters for the plant models.

Every model parameter of the emulator (vehicle, motor, Sabertooth, sensors) is a field of a
frozen dataclass declared with :func:`param`, which records its unit, its allowed range and a
one-line description. :func:`check` validates an instance (call it from ``__post_init__``) and
:func:`build` turns a plain mapping, e.g. a TOML table, into an instance, checking unknown keys,
types and ranges. Errors are :class:`ParameterError` carrying the dotted key of the offending
value, so the scenario loader can say exactly which line of a file is wrong.

Supported field types: ``float`` (ints accepted), ``int``, ``bool``, ``str`` and nested
parameter dataclasses (a sub-table).
"""

from __future__ import annotations

import dataclasses
import math
import typing
from collections.abc import Mapping
from typing import Any


class ParameterError(ValueError):
    """A parameter is unknown, of the wrong type, missing or out of range.

    ``key`` is the dotted path of the value (``"ranger.cone_deg"``), ``problem`` the reason.
    """

    def __init__(self, key: str, problem: str) -> None:
        super().__init__(f"{key}: {problem}")
        self.key = key
        self.problem = problem


def param(
    default: Any,
    lo: float | None = None,
    hi: float | None = None,
    unit: str = "",
    doc: str = "",
    choices: tuple[str, ...] | None = None,
) -> Any:
    """Declare a parameter field: default, inclusive range [lo, hi], unit and description."""
    meta = {"lo": lo, "hi": hi, "unit": unit, "doc": doc, "choices": choices}
    return dataclasses.field(default=default, metadata=meta)


def _type_name(tp: Any) -> str:
    return getattr(tp, "__name__", str(tp))


def _check_value(key: str, value: Any, tp: Any, meta: Mapping[str, Any]) -> Any:
    """Return ``value`` converted to ``tp`` or raise :class:`ParameterError`."""
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ParameterError(key, f"expected a number, got {type(value).__name__} {value!r}")
        value = float(value)
        if not math.isfinite(value):
            raise ParameterError(key, f"must be finite, got {value!r}")
    elif tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ParameterError(key, f"expected an integer, got {type(value).__name__} {value!r}")
    elif (tp is bool or tp is str) and not isinstance(value, tp):
        got = f"{type(value).__name__} {value!r}"
        raise ParameterError(key, f"expected {_type_name(tp)}, got {got}")
    lo, hi, choices = meta.get("lo"), meta.get("hi"), meta.get("choices")
    if lo is not None and value < lo:
        raise ParameterError(key, f"out of range: {value!r} < minimum {lo!r}")
    if hi is not None and value > hi:
        raise ParameterError(key, f"out of range: {value!r} > maximum {hi!r}")
    if choices is not None and value not in choices:
        raise ParameterError(key, f"must be one of {', '.join(choices)}; got {value!r}")
    return value


def check(obj: Any) -> None:
    """Validate every declared field of the parameter dataclass instance ``obj``."""
    hints = typing.get_type_hints(type(obj))
    for f in dataclasses.fields(obj):
        tp = hints[f.name]
        value = getattr(obj, f.name)
        if dataclasses.is_dataclass(tp):
            if not isinstance(value, tp):
                raise ParameterError(f.name, f"expected {_type_name(tp)}")
            continue
        _check_value(f.name, value, tp, f.metadata)


def build(cls: type, table: Mapping[str, Any], base: Any = None, prefix: str = "") -> Any:
    """Build ``cls`` from ``table``, starting from ``base`` (or the defaults).

    Keys absent from ``table`` keep their value in ``base``; nested dataclass fields take a
    sub-table. Raises :class:`ParameterError` naming ``prefix`` + the key.
    """
    if not isinstance(table, Mapping):
        raise ParameterError(prefix.rstrip(".") or "<root>", "expected a table")
    hints = typing.get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls)}
    current = base if base is not None else cls()
    changes: dict[str, Any] = {}
    for key, value in table.items():
        path = prefix + key
        if key not in fields:
            raise ParameterError(path, f"unknown key (known: {', '.join(sorted(fields))})")
        tp = hints[key]
        if dataclasses.is_dataclass(tp):
            changes[key] = build(tp, value, getattr(current, key), path + ".")
        else:
            changes[key] = _check_value(path, value, tp, fields[key].metadata)
    try:
        return dataclasses.replace(current, **changes)
    except ParameterError as exc:
        raise ParameterError(prefix + exc.key, exc.problem) from None


def as_dict(obj: Any) -> dict[str, Any]:
    """The parameters as a plain, JSON-able (and TOML-able) nested dict."""
    return dataclasses.asdict(obj)
