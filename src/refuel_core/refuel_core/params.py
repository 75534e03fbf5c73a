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

Example::

    @dataclass(frozen=True)
    class SimParams:
        dt_s: float = param(0.01, "integration step [s]", low=1e-4, high=0.1)

    params = load_params(SimParams, "sim_node", params_file="sim.yaml", overrides=["dt_s:=0.02"])
"""

from __future__ import annotations

import dataclasses
import enum
import math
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


def param(
    default: Any,
    description: str,
    *,
    low: float | None = None,
    high: float | None = None,
    choices: Sequence[Any] | None = None,
) -> Any:
    """Declare a parameter field with default, description and optional bounds.

    ``low``/``high`` are inclusive bounds for numbers (and for every element of a numeric list);
    ``choices`` restricts the value to a set. Mutable defaults (lists) are copied per instance.
    """
    metadata = {"description": description, "low": low, "high": high, "choices": choices}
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


def read_params_file(path: str | Path, node_name: str) -> dict[str, Any]:
    """Read the ``ros__parameters`` of ``node_name`` (and of ``/**``) from a ROS 2 YAML file.

    Node-specific values override wildcard ones. Raises :class:`ParameterError` for an unreadable
    file, malformed YAML or a wrong layout.
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ParameterError("--params-file", f"cannot read {path}: {exc.strerror}") from exc
    try:
        doc = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ParameterError("--params-file", f"{path} is not valid YAML: {exc}") from exc
    if doc is None:
        return {}
    if not isinstance(doc, dict):
        raise ParameterError("--params-file", f"{path}: top level must map node names")
    merged: dict[str, Any] = {}
    for key in (_WILDCARD_NODE, node_name, "/" + node_name.lstrip("/")):
        section = doc.get(key)
        if section is None:
            continue
        if not isinstance(section, dict) or "ros__parameters" not in section:
            raise ParameterError(
                "--params-file", f"{path}: '{key}' must contain a 'ros__parameters' map"
            )
        values = section["ros__parameters"] or {}
        if not isinstance(values, dict):
            raise ParameterError("--params-file", f"{path}: '{key}.ros__parameters' is not a map")
        _deep_merge(merged, values)
    return merged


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
        value = yaml.safe_load(raw) if raw.strip() else ""
    except yaml.YAMLError as exc:
        raise ParameterError(name, f"cannot parse value {raw!r}: {exc}") from exc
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
) -> T:
    """Build and validate ``cls`` from defaults, YAML file(s), a mapping and ``name:=value``
    overrides.

    Later sources win: files in order, then ``values``, then ``overrides``.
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
        _deep_merge(merged, read_params_file(path, node_name))
    if values:
        _deep_merge(merged,
                    _nest(values.items()) if any("." in k for k in values) else dict(values))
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
            value = _coerce(full, hint, values[name])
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


def _coerce(name: str, hint: Any, value: Any) -> Any:
    """Check ``value`` against the annotation ``hint``; ints widen to float, lists to tuples."""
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
                return _coerce(name, arg, value)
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
            return tuple(_coerce(f"{name}[{i}]", a, v)
                         for i, (a, v) in enumerate(zip(args, value, strict=True)))
        elem = args[0] if args else Any
        return tuple(_coerce(f"{name}[{i}]", elem, v) for i, v in enumerate(value))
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
        if not math.isfinite(value):
            raise ParameterError(name, f"must be finite, got {value!r}")
        return value
    if hint is str:
        if not isinstance(value, str):
            raise ParameterError(name, f"expected a string, got {value!r}")
        return value
    if isinstance(hint, type) and not isinstance(value, hint):
        raise ParameterError(name, f"expected {hint.__name__}, got {type(value).__name__}")
    return value
