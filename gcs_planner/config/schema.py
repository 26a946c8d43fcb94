"""A small typed YAML -> frozen dataclass parser.

It maps a YAML mapping onto a dataclass by the dataclass's fields and type hints, so
a field added to e.g. :class:`~gcs_planner.config.model.PlannerParams` is configurable at
once. It checks required keys, unknown keys, types (``bool``, ``int``, ``float``,
``str``, fixed and variable tuples, ``X | None``, nested dataclasses), units and
ranges (the tables of :mod:`gcs_planner.config.rules`). Every problem is a
:class:`~gcs_planner.errors.ConfigError` naming the file, the key path
(``towers[3].type``) and what was expected, with the YAML line where known.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import re
import reprlib
import types
import typing
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

import yaml

from gcs_planner.config.rules import (
    ALIASES,
    CHOICES,
    HEADINGS,
    MAX_CHARS,
    MAX_TEXT_CHARS,
    RANGES,
    UNIT_FACTORS,
    UNITS,
)
from gcs_planner.errors import ConfigError
from gcs_planner.escape import has_unsafe
from gcs_planner.geo import wrap_360
from gcs_planner.input_file import load_yaml_text, one_line, read_input_text

_NUMBER_WITH_UNIT = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*(\S.*?)?\s*$")


class YamlMap(dict):
    """A YAML mapping that remembers the line of each key (1-based)."""

    lines: dict[Any, int]


class _Seq(list):
    """A YAML sequence that remembers the line of each item (1-based)."""

    lines: list[int]


class _DuplicateKey(Exception):
    """Raised inside the YAML loader; turned into a ConfigError by :func:`read_yaml`."""

    def __init__(self, key: object, line: int) -> None:
        super().__init__(key)
        self.key, self.line = key, line


class _MarkedLoader(getattr(yaml, "CSafeLoader", yaml.SafeLoader)):  # libyaml: ~10x faster
    """Safe loader whose mappings and sequences keep line numbers."""

    _plain_tags: dict[str, str] = {}

    def resolve(self, kind: Any, value: Any, implicit: Any) -> str:
        """PyYAML's tag resolution (Python regular expressions, half the load time of a
        40 000-job batch file), remembered for plain scalars: their tag depends on the
        text alone."""
        if kind is not yaml.ScalarNode or not implicit[0] or not isinstance(value, str):
            return super().resolve(kind, value, implicit)
        tags = _MarkedLoader._plain_tags
        tag = tags.get(value)
        if tag is None:
            if len(tags) > 100_000:
                tags.clear()
            tag = tags[value] = super().resolve(kind, value, implicit)
        return tag


def _construct_map(loader: _MarkedLoader, node: yaml.MappingNode) -> YamlMap:
    loader.flatten_mapping(node)
    out = YamlMap()
    out.lines = {}
    for key_node, value_node in node.value:
        key = loader.construct_object(key_node, deep=True)
        line = key_node.start_mark.line + 1
        if isinstance(key, (list, dict)):
            raise _DuplicateKey(f"unhashable key {key!r}", line)
        if key in out:
            raise _DuplicateKey(key, line)
        out[key] = loader.construct_object(value_node, deep=True)
        out.lines[key] = line
    return out


def _construct_seq(loader: _MarkedLoader, node: yaml.SequenceNode) -> _Seq:
    out = _Seq(loader.construct_object(child, deep=True) for child in node.value)
    out.lines = [child.start_mark.line + 1 for child in node.value]
    return out


_MarkedLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_map)
_MarkedLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_SEQUENCE_TAG, _construct_seq)


def read_yaml(path: str | Path, top_limits: dict | None = None) -> Any:
    """Read a YAML file safely; malformed YAML is a ConfigError with line and column.

    Every file goes through the input guard (:mod:`gcs_planner.input_file`: regular
    file, size cap, UTF-8, depth, aliases, number length); ``top_limits`` as there.
    """
    name = str(path)

    def fail(reason: str) -> ConfigError:
        hint = ", expected a YAML file" if reason == "file not found" else ""
        return ConfigError(name, None, reason + hint)

    text = read_input_text(path, fail)
    try:
        return load_yaml_text(text, fail, _MarkedLoader, top_limits=top_limits)
    except _DuplicateKey as exc:
        raise ConfigError(name, str(exc.key), f"duplicate key (line {exc.line})") from None


@dataclass(frozen=True)
class Where:
    """A place in a YAML document: file (None: the command line), key path and (if known) line."""

    file: str | None
    path: str = ""
    line: int | None = None

    def key(self, name: str, container: Any = None) -> Where:
        """The place of key ``name`` inside this mapping."""
        line = getattr(container, "lines", {}).get(name, self.line)
        return Where(self.file, f"{self.path}.{name}" if self.path else name, line)

    def index(self, i: int, container: Any = None) -> Where:
        """The place of item ``i`` inside this sequence."""
        lines = getattr(container, "lines", None)
        line = lines[i] if lines is not None and i < len(lines) else self.line
        return Where(self.file, f"{self.path}[{i}]", line)

    def error(self, message: str) -> ConfigError:
        """A ConfigError at this place (the caller raises it)."""
        suffix = f" (line {self.line})" if self.line is not None else ""
        return ConfigError(self.file, self.path or None, message + suffix)


_SHOW = reprlib.Repr()
_SHOW.maxlist = _SHOW.maxtuple = _SHOW.maxdict = 4
_SHOW.maxlevel = 2
_SHOW.maxstring = _SHOW.maxother = 40


def show(value: Any) -> str:
    """A short description of a YAML value for messages: ``'abc' (str)``.

    Bounded before it is built (reprlib): the repr of an alias bomb's value is billions
    of characters, and ``repr(...)[:40]`` built it all first (78 s, 5.9 GB)."""
    text = one_line(_SHOW.repr(value), 40)
    return f"{text} ({type(value).__name__})"


def field_names(cls: type) -> list[str]:
    """The init fields of a dataclass, in order."""
    return [f.name for f in dataclasses.fields(cls) if f.init]


def is_required(f: dataclasses.Field) -> bool:
    """True if a dataclass field has no default."""
    missing = dataclasses.MISSING
    return f.default is missing and f.default_factory is missing  # type: ignore[misc]


def parse_dataclass(cls: type, value: Any, where: Where, skip: tuple[str, ...] = ()) -> Any:
    """Build ``cls`` from a YAML mapping (fields in ``skip`` are left to defaults)."""
    return cls(**parse_fields(cls, value, where, skip=skip))


def reject_unknown(data: dict, allowed: list[str] | tuple[str, ...], where: Where) -> None:
    """ConfigError at the first key of ``data`` not in ``allowed``: ``<path>.<key>: unknown
    key (did you mean 'x'?), expected one of: ...`` (the hint when a name is close)."""
    for key in data:
        if key not in allowed:
            hint = difflib.get_close_matches(str(key), list(allowed), n=1)
            close = f" (did you mean {hint[0]!r}?)" if hint else ""
            raise where.key(str(key), data).error(
                f"unknown key{close}, expected one of: {', '.join(allowed)}"
            )


def parse_fields(
    cls: type,
    value: Any,
    where: Where,
    skip: tuple[str, ...] = (),
    optional: tuple[str, ...] = (),
    custom: dict[str, Callable[[Any, Where], Any]] | None = None,
) -> dict[str, Any]:
    """Parse a mapping into keyword arguments for ``cls``.

    ``skip`` names fields the caller fills in itself (not accepted as keys);
    ``optional`` names required fields the caller gives a default when absent;
    ``custom`` maps a field to the function that parses its value instead of its type
    (``planner:``, whose keys depend on the algorithm it names).
    """
    fields = {f.name: f for f in dataclasses.fields(cls) if f.init and f.name not in skip}
    data = resolve_aliases(cls, expect_mapping(value, where, list(fields)), where)
    reject_unknown(data, list(fields), where)
    hints = typing.get_type_hints(cls)
    out: dict[str, Any] = {}
    for name, f in fields.items():
        if name not in data:
            if is_required(f) and name not in optional:
                raise where.key(name).error(f"missing required key {name!r} ({_expect(hints[name])})")
            continue
        parse = (custom or {}).get(name)
        if parse is not None:
            out[name] = parse(data[name], where.key(name, data))
            continue
        out[name] = parse_value(hints[name], data[name], where.key(name, data), f"{cls.__name__}.{name}")
    return out


def expect_mapping(value: Any, where: Where, keys: list[str] | None = None) -> dict:
    """``value`` itself if it is a mapping, else a ConfigError listing ``keys``."""
    if isinstance(value, dict):
        return value
    if value is None and not where.path:
        return _fail(where, "the file is empty, expected a YAML mapping")
    listed = f" with keys {', '.join(keys)}" if keys else ""
    return _fail(where, f"expected a mapping{listed}, got {show(value)}")


def resolve_aliases(cls: type, data: dict, where: Where) -> dict:
    """``data`` with the alternative keys of ``cls`` (:data:`~gcs_planner.config.rules.ALIASES`) renamed."""
    aliases = ALIASES.get(cls.__name__, {})
    if not any(k in aliases for k in data):
        return data
    out = YamlMap()
    out.lines = dict(getattr(data, "lines", {}))
    for key, value in data.items():
        name = aliases.get(key, key)
        if name in out:
            raise where.key(str(key), data).error(f"{key!r} and {name!r} both given, expected one")
        out[name] = value
        out.lines[name] = out.lines.get(key, where.line)
    return out


def parse_value(tp: Any, value: Any, where: Where, rule: str) -> Any:
    """Parse one YAML value as type ``tp``; ``rule`` keys the unit/range tables."""
    origin = typing.get_origin(tp)
    if origin in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(tp) if a is not type(None)]
        if value is None and len(args) < len(typing.get_args(tp)):
            return None
        return parse_value(args[0], value, where, rule)
    if origin is tuple:
        return _parse_tuple(typing.get_args(tp), value, where, rule)
    if dataclasses.is_dataclass(tp):
        return parse_dataclass(tp, value, where)
    parser = _SCALARS.get(tp)
    if parser is None:
        raise TypeError(f"config parser: unsupported type {tp!r} for {rule}")
    return parser(value, where, rule)


def _parse_tuple(args: tuple, value: Any, where: Where, rule: str) -> tuple:
    variable = len(args) == 2 and args[1] is Ellipsis
    if isinstance(value, dict) and variable and typing.get_origin(args[0]) is tuple:
        # A mapping where a list of pairs is expected: {220: 5} means ((220, 5),).
        pairs = _Seq([k, v] for k, v in value.items())
        pairs.lines = [getattr(value, "lines", {}).get(k, where.line or 0) for k in value]
        value = pairs
    if not isinstance(value, list):
        return _fail(where, f"expected a list ({_expect_tuple(args)}), got {show(value)}")
    if not variable and len(value) != len(args):
        return _fail(where, f"expected {_expect_tuple(args)}, got {len(value)} items")
    item_types = [args[0]] * len(value) if variable else list(args)
    # a fixed tuple's items may have a rule each: "SafetySpec.conductor_clearance[0]" (kV)
    rules = [f"{rule}[{i}]" if not variable and f"{rule}[{i}]" in RANGES else rule
             for i in range(len(item_types))]
    return tuple(
        parse_value(t, v, where.index(i, value), r)
        for i, (t, v, r) in enumerate(zip(item_types, value, rules))
    )


def _parse_bool(value: Any, where: Where, rule: str) -> bool:
    if isinstance(value, bool):
        return value
    return _fail(where, f"expected true or false, got {show(value)}")


def _parse_int(value: Any, where: Where, rule: str) -> int:
    if isinstance(value, float) and value.is_integer():
        value = int(value)
    if isinstance(value, bool) or not isinstance(value, int):
        return _fail(where, f"expected an integer, got {show(value)}")
    return int(_check_range(value, where, rule))


def _parse_float(value: Any, where: Where, rule: str) -> float:
    number = _number(value, where, rule)
    if not math.isfinite(number):
        return _fail(where, f"expected a finite number, got {show(value)}")
    if rule in HEADINGS:
        return wrap_360(number)
    return float(_check_range(number, where, rule))


def _parse_str(value: Any, where: Where, rule: str) -> str:
    if isinstance(value, int) and not isinstance(value, bool):
        value = str(value)  # unquoted numeric ids such as `id: 12`
    if not isinstance(value, str) or not value.strip():
        return _fail(where, f"expected a non-empty string, got {show(value)}")
    if has_unsafe(value):  # a CR/LF or ESC in an id forged stderr lines and landed raw in HTML
        return _fail(where, f"got {show(value)}, expected text without control characters "
                            "(CR, LF, ESC, NUL ...) or direction overrides")
    most = MAX_CHARS.get(rule, MAX_TEXT_CHARS)
    if len(value) > most:
        return _fail(where, f"got {len(value)} characters, expected at most {most}")
    choices = CHOICES.get(rule)
    if choices is not None and value not in choices:
        return _fail(where, f"got {value!r}, expected one of: {', '.join(choices)}")
    return value


_SCALARS = {bool: _parse_bool, int: _parse_int, float: _parse_float, str: _parse_str}


def _number(value: Any, where: Where, rule: str) -> float:
    """A plain number, or ``"<number> <unit>"`` converted to the field's unit."""
    dim = UNITS.get(rule)
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return float(value)
    expected = f"expected a number{f' in {dim}' if dim else ''}"
    match = _NUMBER_WITH_UNIT.match(value) if isinstance(value, str) else None
    if match is None:
        return _fail(where, f"{expected}, got {show(value)}")
    number, unit = float(match.group(1)), match.group(2)
    if unit is None:
        return number
    factors = UNIT_FACTORS.get(dim or "", {})
    if unit not in factors:
        accepted = f" or a string with a unit: {', '.join(factors)}" if factors else ""
        return _fail(where, f"unit {unit!r} not accepted, {expected}{accepted}")
    return number * factors[unit]


def _check_range(x: float, where: Where, rule: str) -> float:
    allowed = RANGES.get(rule)
    if allowed is not None and not allowed.contains(x):
        return _fail(where, f"got {x:g}, expected a value {allowed.describe()}")
    return x


def _expect(tp: Any) -> str:
    """What a type expects, in words."""
    origin = typing.get_origin(tp)
    if origin in (typing.Union, types.UnionType):
        return " or ".join(_expect(a) for a in typing.get_args(tp))
    if origin is tuple:
        return f"a list ({_expect_tuple(typing.get_args(tp))})"
    if dataclasses.is_dataclass(tp):
        return f"a mapping with keys {', '.join(field_names(tp))}"
    words = {bool: "true or false", int: "an integer", float: "a number", str: "a string"}
    return words.get(tp, "null" if tp is type(None) else getattr(tp, "__name__", str(tp)))


def _expect_tuple(args: tuple) -> str:
    if len(args) == 2 and args[1] is Ellipsis:
        return f"items: {_expect(args[0])}"
    return f"{len(args)} items: " + ", ".join(_expect(a) for a in args)


def _fail(where: Where, message: str) -> Any:
    raise where.error(message)
