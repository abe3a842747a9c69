"""Strict loading of YAML documents into typed dataclasses.

Drake's ``pydrake.common.yaml.yaml_load_typed`` is the ecosystem's loader, but
its errors come from C++ and do not name the nearest valid key, and a missing
field silently keeps its default. drake_ff reads YAML with PyYAML and fills the
dataclasses here, so that every problem is reported as a :class:`ConfigError`
naming the field path, the value and what is allowed. The dataclasses are the
same plain dataclasses ``yaml_load_typed`` would accept.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import types
import typing
from pathlib import Path

import yaml

from drake_ff.errors import ConfigError

_MISSING = dataclasses.MISSING


def read_yaml(path) -> object:
    """Reads a YAML file, turning I/O and syntax problems into ConfigError."""
    path = Path(path)
    try:
        text = path.read_text()
    except FileNotFoundError:
        raise ConfigError(f"file '{path}' does not exist") from None
    except IsADirectoryError:
        raise ConfigError(f"'{path}' is a folder, not a YAML file") from None
    except (OSError, UnicodeDecodeError) as e:
        raise ConfigError(f"file '{path}' cannot be read: {e}") from None
    return parse_yaml(text, source=str(path))


def parse_yaml(text: str, *, source: str = "<string>") -> object:
    """Parses YAML text; a syntax error becomes a one-line ConfigError."""
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(e, "problem", None) or str(e).splitlines()[0]
        raise ConfigError(f"{source}: malformed YAML{where}: {problem}") from None


def nearest(name: str, choices) -> str:
    """A ' (did you mean ...?)' hint, or '' when nothing is close."""
    match = difflib.get_close_matches(str(name), list(choices), n=1, cutoff=0.5)
    return f" (did you mean '{match[0]}'?)" if match else ""


def _type_name(tp) -> str:
    return getattr(tp, "__name__", str(tp))


def _convert(value, tp, where: str):
    origin = typing.get_origin(tp)
    args = typing.get_args(tp)
    if origin in (typing.Union, types.UnionType):
        if value is None and type(None) in args:
            return None
        inner = [a for a in args if a is not type(None)]
        if len(inner) == 1:
            return _convert(value, inner[0], where)
        errors = []
        for a in inner:
            try:
                return _convert(value, a, where)
            except ConfigError as e:
                errors.append(str(e))
        raise ConfigError(errors[0])
    if dataclasses.is_dataclass(tp):
        return from_dict(tp, value, where=where)
    # A bare ``list`` (e.g. ``list | None``) takes items of any type.
    if origin in (list, tuple) or tp in (list, tuple):
        if not isinstance(value, list | tuple):
            raise ConfigError(f"{where}: expected a list, got {value!r}")
        item = args[0] if args else typing.Any
        return [_convert(v, item, f"{where}[{i}]") for i, v in enumerate(value)]
    if origin is dict:
        if not isinstance(value, dict):
            raise ConfigError(f"{where}: expected a mapping, got {value!r}")
        return {k: _convert(v, args[1], f"{where}.{k}") for k, v in value.items()}
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ConfigError(f"{where}: expected a number, got {value!r}")
        try:
            value = float(value)
        except OverflowError:
            # A YAML integer with hundreds of digits does not fit a float.
            raise ConfigError(
                f"{where}: must be a finite number, got an integer too large "
                "for a float (about 1.8e308 at most)"
            ) from None
        if not math.isfinite(value):
            raise ConfigError(f"{where}: must be a finite number, got {value!r}")
        return value
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{where}: expected a whole number, got {value!r}")
        return value
    if tp is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{where}: expected true or false, got {value!r}")
        return value
    if tp is str:
        if not isinstance(value, str):
            raise ConfigError(f"{where}: expected a string, got {value!r}")
        return value
    if tp is typing.Any:
        return value
    raise TypeError(f"unsupported field type {_type_name(tp)} at {where}")


def from_dict(cls, data, *, where: str = "", defaults=None):
    """Builds dataclass ``cls`` from a mapping, strictly.

    Args:
        cls: the dataclass type.
        data: the mapping read from YAML (None counts as an empty mapping).
        where: the field path used in error messages.
        defaults: an instance of ``cls`` whose values fill fields that ``data``
            leaves out; without it, a field with no default is required.

    Raises:
        ConfigError: an unknown key (with the nearest valid one), a missing
            required key, or a value of the wrong type.
    """
    label = where or cls.__name__
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise ConfigError(f"{label}: expected a mapping of fields, got {data!r}")
    hints = typing.get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls)}
    for key in data:
        if key not in fields:
            raise ConfigError(
                f"{label}: unknown key {key!r}{nearest(key, fields)}; "
                f"allowed keys: {', '.join(fields)}"
            )
    values = {}
    for name, field in fields.items():
        path = f"{where}.{name}" if where else name
        if name in data:
            default_sub = getattr(defaults, name) if defaults is not None else None
            tp = hints[name]
            if dataclasses.is_dataclass(tp) and default_sub is not None:
                values[name] = from_dict(
                    tp, data[name], where=path, defaults=default_sub
                )
            else:
                values[name] = _convert(data[name], tp, path)
        elif defaults is not None:
            values[name] = getattr(defaults, name)
        elif field.default is _MISSING and field.default_factory is _MISSING:
            raise ConfigError(f"{label}: missing required key '{name}'")
    return cls(**values)


def to_dict(obj):
    """The plain-data (YAML/JSON-ready) form of a dataclass tree."""
    if dataclasses.is_dataclass(obj):
        return {f.name: to_dict(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
    if isinstance(obj, list | tuple):
        return [to_dict(v) for v in obj]
    if isinstance(obj, dict):
        return {k: to_dict(v) for k, v in obj.items()}
    return obj
