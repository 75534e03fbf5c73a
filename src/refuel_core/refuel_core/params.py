"""Frozen, self-validating parameter dataclasses loaded from ROS 2 style YAML.

Every node (and every in-process core) takes its parameters as one frozen dataclass. The dataclass
declares each field with its type, default and a description in ``field(metadata=...)``; this
module loads such a dataclass from

* a YAML file in the ROS 2 layout ``node_name: {ros__parameters: {name: value}}`` (``/**`` as the
  node name applies to every node, as in ROS 2),
* ``name:=value`` overrides (the ``-p`` convention of ``--ros-args``),

and validates it: unknown names, wrong types, non-finite numbers and the dataclass's own
``__post_init__`` checks raise :class:`ParameterError` naming the parameter at fault. Nested
dataclasses are addressed with dots (``wind.sigma_w_mps``), as ROS 2 does for nested YAML maps.

Every YAML document (files and ``-p`` values) is read by :class:`YamlLoader`: PyYAML's safe
loader with the numbers of the YAML 1.2 core schema (``1e3``, ``2e-2``, ``+1.5``, ``.5``,
``0x1F``, ``0o17``, ``.inf``, ``.nan``; ``_`` between digits and ``0b101`` as before), no
timestamps, and the booleans PyYAML has always read (``true``/``false`` and the YAML 1.1 words
``yes``/``no``/``on``/``off``, which ROS 2's own parameter parser takes too). A file that is not
UTF-8 or not YAML raises :class:`YamlFileError` naming the file (and the line and column).

As in ROS 2 (``--params-file`` at node start), a file without a section for the node gives the
node nothing: one file may hold many nodes' sections. A caller that needs its section (a scenario
file) asks for it with ``require_section=True``.

Example::

    @dataclass(frozen=True)
    class SimParams:
        dt_s: float = param(0.01, "integration step [s]", low=1e-4, high=0.1)

    params = load_params(SimParams, "sim_node", params_file="sim.yaml", overrides=["dt_s:=0.02"])
"""

from __future__ import annotations

import copy
import dataclasses
import enum
import functools
import math
import re
import types
import typing
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any, TypeVar

import yaml

T = TypeVar("T")

#: Exit status of a node stopped by a bad parameter (POSIX "usage error", as argparse uses).
PARAMETER_ERROR_EXIT_CODE = 2

_WILDCARD_NODE = "/**"
#: Name under which file-level problems (unreadable, malformed, wrong layout) are reported.
PARAMS_FILE_PARAMETER = "--params-file"
#: Key of a node section's parameter map (the ROS 2 layout).
ROS_PARAMETERS_KEY = "ros__parameters"
#: Metadata key of :func:`param` that lets a float field take ``.inf``/``.nan``.
ALLOW_NON_FINITE_KEY = "allow_non_finite"

_INT_TAG = "tag:yaml.org,2002:int"
_FLOAT_TAG = "tag:yaml.org,2002:float"
#: PyYAML's implicit types this loader replaces (numbers) or drops (YAML 1.1 timestamps and the
#: ``=`` value key, neither in the YAML 1.2 core schema and both meaningless to parameters).
_REPLACED_TAGS = frozenset(
    {_INT_TAG, _FLOAT_TAG, "tag:yaml.org,2002:timestamp", "tag:yaml.org,2002:value"}
)
_DIGITS = r"[0-9](?:_?[0-9])*"
#: Integers: YAML 1.2 core (decimal, ``0o`` octal, ``0x`` hex) plus ``0b`` binary, a sign on every
#: form and ``_`` between digits (PyYAML's YAML 1.1 reading took these, so old files keep working).
_INT_PATTERN = re.compile(
    rf"""^(?:[-+]?{_DIGITS}
    |[-+]?0o[0-7](?:_?[0-7])*
    |[-+]?0x[0-9a-fA-F](?:_?[0-9a-fA-F])*
    |[-+]?0b[01](?:_?[01])*)$""",
    re.VERBOSE,
)
#: Floats: YAML 1.2 core ``[-+]?(\.[0-9]+|[0-9]+(\.[0-9]*)?)([eE][-+]?[0-9]+)?``, infinities and
#: NaN, with ``_`` between digits.
_FLOAT_PATTERN = re.compile(
    rf"""^(?:[-+]?(?:\.{_DIGITS}|{_DIGITS}(?:\.(?:{_DIGITS})?)?)(?:[eE][-+]?[0-9]+)?
    |[-+]?\.(?:inf|Inf|INF)
    |\.(?:nan|NaN|NAN))$""",
    re.VERBOSE,
)
_INT_FIRST_CHARS = "-+0123456789"
_FLOAT_FIRST_CHARS = "-+.0123456789"
_PREFIXED_INT_MARKERS = ("0x", "0o", "0b")
_INF_TEXT = ".inf"
_NAN_TEXT = ".nan"


class ParameterError(ValueError):
    """A parameter file or value is invalid; the message names the parameter."""

    def __init__(self, name: str, problem: str) -> None:
        super().__init__(f"parameter '{name}': {problem}")
        self.name = name
        self.problem = problem

    def __reduce__(self) -> tuple[type[ParameterError], tuple[str, str]]:
        # Rebuilt from (name, problem), not from the formatted message alone: an error raised in a
        # worker process (a Monte Carlo pool) must reach the parent intact, not as a broken pool.
        return (type(self), (self.name, self.problem))


class YamlFileError(ValueError):
    """A YAML file cannot be read, is not UTF-8 text or is not YAML; the message names the file."""

    def __init__(self, path: str | Path, problem: str) -> None:
        super().__init__(problem)
        self.path = str(path)
        self.problem = problem

    def __reduce__(self) -> tuple[type[YamlFileError], tuple[str, str]]:
        return (type(self), (self.path, self.problem))


def _construct_int(loader: yaml.SafeLoader, node: yaml.ScalarNode) -> int:
    text = str(loader.construct_scalar(node))
    digits = text.lstrip("+-")
    base = 0 if digits[:2].lower() in _PREFIXED_INT_MARKERS else 10
    try:
        return int(text, base)
    except ValueError:
        raise yaml.constructor.ConstructorError(
            None, None, f"{text!r} is not an integer", node.start_mark
        ) from None


def _construct_float(loader: yaml.SafeLoader, node: yaml.ScalarNode) -> float:
    text = str(loader.construct_scalar(node))
    lowered = text.lower()
    if lowered.lstrip("+-") == _INF_TEXT:
        return -math.inf if lowered.startswith("-") else math.inf
    if lowered == _NAN_TEXT:
        return math.nan
    try:
        return float(text)
    except ValueError:
        raise yaml.constructor.ConstructorError(
            None, None, f"{text!r} is not a number", node.start_mark
        ) from None


class YamlLoader(yaml.SafeLoader):
    """PyYAML's safe loader with YAML 1.2 core numbers and no timestamps (see the module doc)."""

    yaml_implicit_resolvers = {
        first: [(tag, regexp) for tag, regexp in resolvers if tag not in _REPLACED_TAGS]
        for first, resolvers in yaml.SafeLoader.yaml_implicit_resolvers.items()
    }


# Integers first: every integer also matches the float pattern, and the first match wins.
YamlLoader.add_implicit_resolver(_INT_TAG, _INT_PATTERN, list(_INT_FIRST_CHARS))
YamlLoader.add_implicit_resolver(_FLOAT_TAG, _FLOAT_PATTERN, list(_FLOAT_FIRST_CHARS))
YamlLoader.add_constructor(_INT_TAG, _construct_int)
YamlLoader.add_constructor(_FLOAT_TAG, _construct_float)


class YamlDumper(yaml.SafeDumper):
    """PyYAML's safe dumper resolving like :class:`YamlLoader`: a string that the loader would read
    as a number (``1e3``) is written quoted, so what is dumped reads back the same."""

    yaml_implicit_resolvers = YamlLoader.yaml_implicit_resolvers


#: Parsed YAML documents kept by their text: every in-process run reads the same parameter
#: files and overrides again, and parsing them was about a tenth of a second of each run.
YAML_CACHE_SIZE = 256


@functools.lru_cache(maxsize=YAML_CACHE_SIZE)
def _parse_yaml(text: str) -> Any:
    return yaml.load(text, Loader=YamlLoader)


def load_yaml(text: str) -> Any:
    """Parse one YAML document with :class:`YamlLoader` (``yaml.YAMLError`` on bad YAML); a
    fresh copy of the cached parse of the same text, so the caller may change it."""
    return copy.deepcopy(_parse_yaml(text))


def dump_yaml(data: Any) -> str:
    """Write ``data`` as YAML that :func:`load_yaml` reads back as ``data``."""
    return str(yaml.dump(data, Dumper=YamlDumper, sort_keys=False))


def describe_yaml_error(exc: yaml.YAMLError) -> str:
    """One line for a YAML error: what is wrong and, where known, the line and column (1-based)."""
    if isinstance(exc, yaml.reader.ReaderError):
        return f"{exc.reason}: character #x{exc.character:04x} at offset {exc.position}"
    if isinstance(exc, yaml.MarkedYAMLError):
        what = ": ".join(part for part in (exc.context, exc.problem) if part) or "syntax error"
        mark = exc.problem_mark or exc.context_mark
        if mark is not None:
            return f"line {mark.line + 1}, column {mark.column + 1}: {what}"
        return what
    first = str(exc).strip().splitlines()
    return first[0] if first else type(exc).__name__


def read_yaml_file(path: str | Path) -> Any:
    """Read and parse one YAML file with :class:`YamlLoader`.

    Raises :class:`YamlFileError` naming the file for an unreadable file, bytes that are not
    UTF-8 (a binary file) and YAML syntax errors (with line and column).
    """
    path = Path(path)
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise YamlFileError(path, f"cannot read {path}: {exc.strerror or exc}") from None
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise YamlFileError(
            path,
            f"{path} is not UTF-8 text (byte 0x{data[exc.start]:02x} at offset {exc.start}); "
            "a YAML file must be UTF-8",
        ) from None
    try:
        return load_yaml(text)
    except yaml.YAMLError as exc:
        raise YamlFileError(path, f"{path} is not valid YAML: {describe_yaml_error(exc)}") from None


def param(
    default: Any,
    description: str,
    *,
    low: float | None = None,
    high: float | None = None,
    choices: Sequence[Any] | None = None,
    allow_non_finite: bool = False,
) -> Any:
    """Declare a parameter field with default, description and optional bounds.

    ``low``/``high`` are inclusive bounds for numbers (and for every element of a numeric list);
    ``choices`` restricts the value to a set. Mutable defaults (lists) are copied per instance.
    A float field refuses ``.inf`` and ``.nan`` unless ``allow_non_finite`` is set.
    """
    metadata = {
        "description": description,
        "low": low,
        "high": high,
        "choices": choices,
        ALLOW_NON_FINITE_KEY: allow_non_finite,
    }
    if isinstance(default, list | dict):
        frozen = tuple(default) if isinstance(default, list) else default
        return dataclasses.field(default_factory=lambda: frozen, metadata=metadata)
    if dataclasses.is_dataclass(default) and not isinstance(default, type):
        return dataclasses.field(default_factory=lambda: default, metadata=metadata)
    return dataclasses.field(default=default, metadata=metadata)


def describe(cls: type) -> list[tuple[str, str, Any, str]]:
    """List ``(name, type, default, description)`` for every parameter, nested ones dotted."""
    rows: list[tuple[str, str, Any, str]] = []
    hints = typing.get_type_hints(cls)
    for f in dataclasses.fields(cls):
        hint = hints[f.name]
        default = _default_of(f)
        if dataclasses.is_dataclass(hint) and isinstance(hint, type):
            for sub in describe(hint):
                rows.append((f"{f.name}.{sub[0]}", sub[1], sub[2], sub[3]))
            continue
        rows.append((f.name, _type_name(hint), default, f.metadata.get("description", "")))
    return rows


def _default_of(f: dataclasses.Field[Any]) -> Any:
    if f.default is not dataclasses.MISSING:
        return f.default
    if f.default_factory is not dataclasses.MISSING:
        return f.default_factory()
    return dataclasses.MISSING


def _type_name(hint: Any) -> str:
    return getattr(hint, "__name__", str(hint))


def read_params_file(
    path: str | Path, node_name: str, *, require_section: bool = False
) -> dict[str, Any]:
    """Read the ``ros__parameters`` of ``node_name`` (and of ``/**``) from a ROS 2 YAML file.

    Node-specific values override wildcard ones. As ROS 2 does at node start, an empty file or one
    without a section for the node gives no values, unless ``require_section`` is set: then the
    file must hold a ``node_name: ros__parameters:`` section. Raises :class:`ParameterError`
    naming the file for an unreadable, undecodable or malformed file, a top level that is not a
    map, a section without a ``ros__parameters`` map and (``require_section``) a missing section.
    """
    path = Path(path)
    try:
        doc = read_yaml_file(path)
    except YamlFileError as exc:
        raise ParameterError(PARAMS_FILE_PARAMETER, str(exc)) from None
    own_keys = (node_name, "/" + node_name.lstrip("/"))
    if doc is None:
        if require_section:
            raise ParameterError(
                PARAMS_FILE_PARAMETER,
                f"{path} is empty; it needs a '{node_name}: {ROS_PARAMETERS_KEY}:' section",
            )
        return {}
    if not isinstance(doc, dict):
        raise ParameterError(
            PARAMS_FILE_PARAMETER,
            f"{path}: top level must map node names, got {_yaml_kind(doc)}",
        )
    if require_section and not any(key in doc for key in own_keys):
        found = ", ".join(repr(str(key)) for key in doc) or "none"
        raise ParameterError(
            PARAMS_FILE_PARAMETER,
            f"{path} has no '{node_name}' section (a '{node_name}: {ROS_PARAMETERS_KEY}:' map); "
            f"sections found: {found}",
        )
    merged: dict[str, Any] = {}
    for key in (_WILDCARD_NODE, *own_keys):
        if key not in doc:
            continue
        section = doc[key]
        if not isinstance(section, dict) or ROS_PARAMETERS_KEY not in section:
            raise ParameterError(
                PARAMS_FILE_PARAMETER,
                f"{path}: '{key}' must contain a '{ROS_PARAMETERS_KEY}' map",
            )
        values = section[ROS_PARAMETERS_KEY] or {}
        if not isinstance(values, dict):
            raise ParameterError(
                PARAMS_FILE_PARAMETER, f"{path}: '{key}.{ROS_PARAMETERS_KEY}' is not a map"
            )
        _deep_merge(merged, values)
    return merged


def _yaml_kind(value: Any) -> str:
    """How a YAML value reads in a message: ``a list``, ``a string``, ``a number``."""
    if isinstance(value, list):
        return "a list"
    if isinstance(value, str):
        return "a string"
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, int | float):
        return "a number"
    return type(value).__name__


def _deep_merge(into: dict[str, Any], new: Mapping[str, Any]) -> None:
    for key, value in new.items():
        if isinstance(value, dict) and isinstance(into.get(key), dict):
            _deep_merge(into[key], value)
        else:
            into[key] = value


def parse_override(text: str) -> tuple[str, Any]:
    """Parse one ``name:=value`` override; the value is read as YAML (``1.5``, ``true``,
    ``[1,2]``)."""
    if ":=" not in text:
        raise ParameterError(text, "override must have the form name:=value")
    name, raw = text.split(":=", 1)
    name = name.strip()
    if not name:
        raise ParameterError(text, "override has an empty name")
    try:
        value = load_yaml(raw) if raw.strip() else ""
    except yaml.YAMLError as exc:
        raise ParameterError(
            name, f"cannot parse value {raw!r}: {describe_yaml_error(exc)}"
        ) from None
    return name, value


def _nest(flat: Iterable[tuple[str, Any]]) -> dict[str, Any]:
    nested: dict[str, Any] = {}
    for dotted, value in flat:
        parts = dotted.split(".")
        cursor = nested
        for part in parts[:-1]:
            nxt = cursor.setdefault(part, {})
            if not isinstance(nxt, dict):
                raise ParameterError(dotted, f"'{part}' is not a group of parameters")
            cursor = nxt
        cursor[parts[-1]] = value
    return nested


def load_params(
    cls: type[T],
    node_name: str,
    *,
    params_file: str | Path | Sequence[str | Path] | None = None,
    overrides: Sequence[str] = (),
    values: Mapping[str, Any] | None = None,
    require_section: bool = False,
) -> T:
    """Build and validate ``cls`` from defaults, YAML file(s), a mapping and ``name:=value``
    overrides.

    Later sources win: files in order, then ``values``, then ``overrides``. With
    ``require_section`` every file must hold a ``node_name`` section (see
    :func:`read_params_file`).
    """
    merged: dict[str, Any] = {}
    files: Sequence[str | Path]
    if params_file is None:
        files = ()
    elif isinstance(params_file, str | Path):
        files = (params_file,)
    else:
        files = params_file
    for path in files:
        _deep_merge(merged, read_params_file(path, node_name, require_section=require_section))
    if values:
        _deep_merge(
            merged, _nest(values.items()) if any("." in k for k in values) else dict(values)
        )
    if overrides:
        _deep_merge(merged, _nest(parse_override(o) for o in overrides))
    return build(cls, merged)


def build(cls: type[T], values: Mapping[str, Any], prefix: str = "") -> T:
    """Construct dataclass ``cls`` from a nested mapping, checking names, types and bounds."""
    if not (dataclasses.is_dataclass(cls) and isinstance(cls, type)):
        raise TypeError(f"{cls!r} is not a dataclass type")
    hints = typing.get_type_hints(cls)
    known = {f.name: f for f in dataclasses.fields(cls) if f.init}
    for name in values:
        if name not in known:
            raise ParameterError(f"{prefix}{name}", f"unknown parameter for {cls.__name__}")
    kwargs: dict[str, Any] = {}
    for name, f in known.items():
        full = f"{prefix}{name}"
        hint = hints[name]
        if name in values:
            value = _coerce(
                full, hint, values[name], bool(f.metadata.get(ALLOW_NON_FINITE_KEY, False))
            )
        else:
            default = _default_of(f)
            if default is dataclasses.MISSING:
                raise ParameterError(full, "is required and has no default")
            value = default
        if dataclasses.is_dataclass(hint) and isinstance(hint, type):
            if isinstance(value, Mapping):
                value = build(hint, value, prefix=full + ".")
        else:
            _check_bounds(full, f.metadata, value)
        kwargs[name] = value
    try:
        return cls(**kwargs)
    except ParameterError:
        raise
    except (ValueError, TypeError) as exc:
        raise ParameterError(prefix.rstrip(".") or cls.__name__, str(exc)) from exc


def _check_bounds(name: str, meta: Mapping[str, Any], value: Any) -> None:
    choices = meta.get("choices")
    if choices is not None and value not in choices:
        raise ParameterError(name, f"{value!r} is not one of {list(choices)}")
    low, high = meta.get("low"), meta.get("high")
    items = value if isinstance(value, tuple) else (value,)
    for item in items:
        if isinstance(item, bool) or not isinstance(item, int | float):
            continue
        if low is not None and item < low:
            raise ParameterError(name, f"{item!r} is below the minimum {low}")
        if high is not None and item > high:
            raise ParameterError(name, f"{item!r} is above the maximum {high}")


def _coerce(name: str, hint: Any, value: Any, allow_non_finite: bool = False) -> Any:
    """Check ``value`` against the annotation ``hint``; ints widen to float, lists to tuples.

    Floats (and float elements) must be finite unless ``allow_non_finite``.
    """
    origin = typing.get_origin(hint)
    args = typing.get_args(hint)
    if origin in (typing.Union, types.UnionType):
        if value is None and type(None) in args:
            return None
        errors = []
        for arg in args:
            if arg is type(None):
                continue
            try:
                return _coerce(name, arg, value, allow_non_finite)
            except ParameterError as exc:
                errors.append(exc.problem)
        raise ParameterError(name, "; ".join(errors))
    if origin is typing.Literal:
        if value not in args:
            raise ParameterError(name, f"{value!r} is not one of {list(args)}")
        return value
    if origin in (tuple, list, Sequence):
        if not isinstance(value, list | tuple):
            raise ParameterError(name, f"expected a list, got {type(value).__name__}")
        if origin is tuple and args and args[-1] is not Ellipsis:
            if len(value) != len(args):
                raise ParameterError(name, f"expected {len(args)} elements, got {len(value)}")
            return tuple(
                _coerce(f"{name}[{i}]", a, v, allow_non_finite)
                for i, (a, v) in enumerate(zip(args, value, strict=True))
            )
        elem = args[0] if args else Any
        return tuple(
            _coerce(f"{name}[{i}]", elem, v, allow_non_finite) for i, v in enumerate(value)
        )
    if hint is Any:
        return value
    if isinstance(hint, type) and issubclass(hint, enum.Enum):
        if isinstance(value, hint):
            return value
        try:
            return hint(value)
        except ValueError:
            try:
                return hint[str(value).upper()]
            except KeyError:
                raise ParameterError(
                    name, f"{value!r} is not one of {[m.value for m in hint]}"
                ) from None
    if dataclasses.is_dataclass(hint) and isinstance(hint, type):
        if isinstance(value, hint):
            return value
        if not isinstance(value, Mapping):
            raise ParameterError(name, f"expected a map of {hint.__name__} parameters")
        return value
    if hint is bool:
        if not isinstance(value, bool):
            raise ParameterError(name, f"expected true/false, got {value!r}")
        return value
    if hint is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ParameterError(name, f"expected an integer, got {value!r}")
        return value
    if hint is float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ParameterError(name, f"expected a number, got {value!r}")
        value = float(value)
        if not (allow_non_finite or math.isfinite(value)):
            raise ParameterError(name, f"must be finite, got {value!r}")
        return value
    if hint is str:
        if not isinstance(value, str):
            raise ParameterError(name, f"expected a string, got {value!r}")
        return value
    if isinstance(hint, type) and not isinstance(value, hint):
        raise ParameterError(name, f"expected {hint.__name__}, got {type(value).__name__}")
    return value
