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


class Tagged(dict):
    """A YAML mapping with a ``!Tag``: the kind of a tagged-union value."""

    def __init__(self, tag: str, data):
        super().__init__(data)
        self.tag = tag


class _Loader(yaml.SafeLoader):
    """PyYAML's safe loader that also reads ``!Tag {mapping}`` (Drake's style)."""


def _tagged(loader, suffix, node):
    if isinstance(node, yaml.MappingNode):
        data = loader.construct_mapping(node, deep=True)
    elif isinstance(node, yaml.ScalarNode) and loader.construct_scalar(node) == "":
        data = {}
    else:
        raise ConfigError(
            f"!{suffix} at line {node.start_mark.line + 1}: a tag must mark a "
            "mapping of fields (e.g. !PaperCosine {period: [...]})"
        )
    return Tagged(suffix, data)


_Loader.add_multi_constructor("!", _tagged)


def parse_yaml(text: str, *, source: str = "<string>") -> object:
    """Parses YAML text; a syntax error becomes a one-line ConfigError.

    ``!Name`` tags on mappings are kept (as :class:`Tagged`), for the
    specification's tagged unions; everything else is PyYAML's safe subset.
    """
    try:
        return yaml.load(text, Loader=_Loader)  # noqa: S506 (a SafeLoader)
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(e, "problem", None) or str(e).splitlines()[0]
        raise ConfigError(f"{source}: malformed YAML{where}: {problem}") from None
    except ConfigError as e:
        # A tag on something other than a mapping (raised while constructing).
        raise ConfigError(f"{source}: {e}") from None


def nearest(name: str, choices) -> str:
    """A ' (did you mean ...?)' hint, or '' when nothing is close."""
    match = difflib.get_close_matches(str(name), list(choices), n=1, cutoff=0.5)
    return f" (did you mean '{match[0]}'?)" if match else ""


def _type_name(tp) -> str:
    return getattr(tp, "__name__", str(tp))


def kind_names(cls) -> set[str]:
    """The spellings of a union member's kind: its class name, snake_case too."""
    name = cls.__name__
    snake = "".join(f"_{c.lower()}" if c.isupper() else c for c in name).lstrip("_")
    return {name, name.lower(), snake}


def variant_of(value, choices, where: str):
    """The union member a mapping names by ``!Tag`` or ``kind:``, or None."""
    tag = value.tag if isinstance(value, Tagged) else None
    if tag is None and isinstance(value, dict) and "kind" in value:
        tag = value["kind"]
        if not isinstance(tag, str):
            raise ConfigError(f"{where}.kind = {tag!r}; allowed: a kind name")
    if tag is None:
        return None
    for c in choices:
        if tag in kind_names(c):
            return c
    names = [c.__name__ for c in choices]
    raise ConfigError(
        f"{where}: unknown kind {tag!r}{nearest(tag, names)}; allowed: "
        + ", ".join(f"!{n}" for n in names)
    )


def _convert_variant(value, choices, where: str, default=None, base_dir=None):
    """A tagged-union value: the tag (or ``kind:``) picks the dataclass.

    An untagged mapping keeps the kind of ``default`` (the field's current
    value) and changes only the fields it names.
    """
    if dataclasses.is_dataclass(value) and type(value) in choices:
        return value
    if not isinstance(value, dict):
        names = ", ".join(f"!{c.__name__}" for c in choices)
        raise ConfigError(
            f"{where}: expected a mapping of fields, got {value!r}; "
            f"allowed kinds: {names}"
        )
    cls = variant_of(value, choices, where)
    data = {k: v for k, v in value.items() if k != "kind"}
    if cls is None:
        cls = type(default) if default is not None else choices[0]
    base = default if type(default) is cls else None
    if base is None:
        base = cls()
    return from_dict(cls, data, where=where, defaults=base, base_dir=base_dir)


def _convert(value, tp, where: str, default=None, base_dir=None):
    origin = typing.get_origin(tp)
    args = typing.get_args(tp)
    if origin in (typing.Union, types.UnionType):
        if value is None and type(None) in args:
            return None
        inner = [a for a in args if a is not type(None)]
        if len(inner) == 1:
            return _convert(value, inner[0], where)
        if all(dataclasses.is_dataclass(a) for a in inner):
            return _convert_variant(value, inner, where, default, base_dir)
        errors = []
        if isinstance(value, list | tuple):
            # A list is most likely meant for the list member: its error first.
            inner.sort(key=lambda a: typing.get_origin(a) is not list)
        for a in inner:
            try:
                return _convert(value, a, where)
            except ConfigError as e:
                errors.append(str(e))
        raise ConfigError(errors[0])
    if dataclasses.is_dataclass(tp):
        return from_dict(tp, value, where=where, defaults=default, base_dir=base_dir)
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


def from_dict(cls, data, *, where: str = "", defaults=None, base_dir=None):
    """Builds dataclass ``cls`` from a mapping, strictly.

    Args:
        cls: the dataclass type.
        data: the mapping read from YAML (None counts as an empty mapping).
        where: the field path used in error messages.
        defaults: an instance of ``cls`` whose values fill fields that ``data``
            leaves out; without it, a field with no default is required.
        base_dir: the folder of the YAML file; a relative path in a field
            marked ``metadata={"path": True}`` is resolved against it (None:
            left as it is, i.e. relative to the working directory).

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
    if isinstance(data, Tagged):
        raise ConfigError(
            f"{label}: a !{data.tag} tag here, where no kinds are to choose from; "
            "allowed: a plain mapping"
        )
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
            value = _convert(data[name], hints[name], path, default_sub, base_dir)
            if field.metadata.get("path") and value and base_dir is not None:
                p = Path(value).expanduser()
                value = str(p if p.is_absolute() else Path(base_dir) / p)
            values[name] = value
        elif defaults is not None:
            values[name] = getattr(defaults, name)
        elif field.default is _MISSING and field.default_factory is _MISSING:
            raise ConfigError(f"{label}: missing required key '{name}'")
    return cls(**values)


def to_dict(obj, *, tagged: tuple = ()):
    """The plain-data (YAML/JSON-ready) form of a dataclass tree.

    A value of a tagged-union field gets a ``kind`` key naming its class
    (the spelling :func:`from_dict` accepts back). Objects that are not data
    (a Drake trajectory given through the API) give their ``to_data()``.
    """
    if dataclasses.is_dataclass(obj):
        if hasattr(obj, "to_data"):
            out = obj.to_data()
        else:
            out = {
                f.name: to_dict(getattr(obj, f.name)) for f in dataclasses.fields(obj)
            }
        hints = typing.get_type_hints(type(obj))
        for f in dataclasses.fields(obj):
            if _is_variant(hints[f.name]) and f.name in out:
                out[f.name] = {
                    "kind": type(getattr(obj, f.name)).__name__,
                    **out[f.name],
                }
        return out
    if isinstance(obj, complex):
        return [obj.real, obj.imag]
    if isinstance(obj, list | tuple):
        return [to_dict(v) for v in obj]
    if isinstance(obj, dict):
        return {k: to_dict(v) for k, v in obj.items()}
    return obj


def _is_variant(tp) -> bool:
    """True for a Union of two or more dataclasses (a tagged-union field)."""
    if typing.get_origin(tp) not in (typing.Union, types.UnionType):
        return False
    inner = [a for a in typing.get_args(tp) if a is not type(None)]
    return len(inner) > 1 and all(dataclasses.is_dataclass(a) for a in inner)


def variant_choices(cls, name: str) -> tuple:
    """The dataclasses a tagged-union field of ``cls`` can hold (or ())."""
    tp = typing.get_type_hints(cls)[name]
    if not _is_variant(tp):
        return ()
    return tuple(a for a in typing.get_args(tp) if a is not type(None))


class _Dumper(yaml.SafeDumper):
    """PyYAML's safe dumper that writes :class:`Tagged` mappings with their tag."""


_Dumper.add_representer(
    Tagged, lambda dumper, data: dumper.represent_mapping(f"!{data.tag}", dict(data))
)


def dump_yaml(data) -> str:
    """YAML text of plain data; :class:`Tagged` mappings keep their ``!Tag``."""
    return yaml.dump(data, Dumper=_Dumper, sort_keys=False)
