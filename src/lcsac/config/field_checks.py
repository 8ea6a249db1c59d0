"""One config field's value: its type check, the gentle conversions users expect, and its range and choice
checks (`Config.from_dict` and `Config.validate` call these for every field)."""

from __future__ import annotations

import dataclasses
import re
from collections.abc import Callable
from dataclasses import fields
from typing import Any


def _is_int(value: Any) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


# The annotations a field may have: annotation -> (what the error message calls it, the type check).
FIELD_TYPES: dict[str, tuple[str, Callable[[Any], bool]]] = {
    "bool": ("bool", lambda v: isinstance(v, bool)),
    "int": ("int", _is_int),
    "float": ("float", lambda v: _is_int(v) or isinstance(v, float)),
    "str": ("str", lambda v: isinstance(v, str)),
    "list": ("list of positive ints", lambda v: isinstance(v, list) and len(v) > 0
             and all(_is_int(x) and x > 0 for x in v)),
}


def annotation(f: dataclasses.Field) -> str:
    return f.type if isinstance(f.type, str) else getattr(f.type, "__name__", str(f.type))


def check_annotations(cls: type) -> None:
    """Every field of dataclass `cls` has an annotation the validators know (else TypeError, at import)."""
    if unknown := [f"{f.name}: {annotation(f)}" for f in fields(cls) if annotation(f) not in FIELD_TYPES]:
        raise TypeError(f"{cls.__name__}: no validator for {', '.join(unknown)}; known: {', '.join(FIELD_TYPES)}")


def coerce(f: dataclasses.Field, raw: Any) -> Any:
    """Gentle conversions users expect: 1e6 for an int field, '3e-4' for a float, a scalar for a list."""
    if f.type == "int" and isinstance(raw, float) and raw.is_integer():
        return int(raw)
    if f.type in ("int", "float") and isinstance(raw, str):
        try:
            number = float(raw)
        except ValueError:
            return raw
        return int(number) if f.type == "int" and number.is_integer() else number
    if f.type == "str" and isinstance(raw, bool) and str(raw).lower() in (f.metadata["choices"] or ()):
        return str(raw).lower()  # a YAML true/false (or a config saved when the field was a bool)
    if f.type == "list" and isinstance(raw, int) and not isinstance(raw, bool):
        return [raw]
    if f.type == "list" and isinstance(raw, tuple):
        return list(raw)
    return raw


def check_field(f: dataclasses.Field, value: Any) -> str | None:
    """None if `value` is allowed for field `f`, else a message naming the key and what is allowed."""
    name, meta, kind = f.name, f.metadata, annotation(f)
    type_name, has_type = FIELD_TYPES[kind]
    if not has_type(value):
        return f"{name}={value!r}: expected {type_name}"
    if kind in ("int", "float"):
        low, high = meta["low"], meta["high"]
        if value != value or value in (float("inf"), float("-inf")):
            return f"{name}={value!r}: must be a finite number"
        if low is not None and (value <= low if meta["low_open"] else value < low):
            return f"{name}={value!r}: must be {'>' if meta['low_open'] else '>='} {low:g}"
        if high is not None and value > high:
            return f"{name}={value!r}: must be <= {high:g}"
    if meta["choices"] and value not in meta["choices"]:
        return f"{name}={value!r}: allowed values are {', '.join(meta['choices'])}"
    if meta["pattern"] and not re.fullmatch(meta["pattern"], value):
        return f"{name}={value!r}: must match {meta['pattern']}"
    return None
