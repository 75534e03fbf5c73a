"""Launch files: which nodes ``refuel launch`` starts, and how.

A launch file is YAML with one ``launch:`` map::

    launch:
      name: demo                      # optional, for log lines
      ready_timeout_s: 30.0           # how long to wait for the graph to match
      stop_timeout_s: 5.0             # per stage of SIGINT -> SIGTERM -> SIGKILL
      stall_timeout_s: 20.0           # lockstep watchdog: longest wall time without a new step
                                      # (null: no watchdog)
      env: {RUST_LOG: warn}           # optional, added to every node's environment
      wait_for_topics: [/chatter]     # optional; default: every topic that the launched nodes
                                      # both publish and subscribe
      nodes:
        - name: talker                # ROS node name (passed as -r __node:=talker)
          module: refuel_graph.demo   # run as `python -m refuel_graph.demo` ...
          # executable: some_script   # ... or a console script on PATH / in the venv
          args: [talker]              # extra arguments before --ros-args
          params_file: talker.yaml    # --params-file (relative to this launch file)
          parameters: {rate_hz: 20.0} # -p name:=value (values as YAML)
          remaps: {/chatter: /chat}   # -r from:=to
          required: false             # if it exits, stop everything (exit status follows it)
          ros_node: true              # false: not a ROS node; do not wait for it in the graph
          stop_last: false            # stopped after every other node (a recorder; always so
                                      # for module refuel_recording.node)
          env: {}                     # extra environment for this node

``refuel launch NAME`` also accepts a name: ``demo`` is the shipped ``config/demo_launch.yaml``,
a scenario name the embedded scenario of that name. Relative paths inside a launch file are
resolved against the launch file's folder. Errors raise :class:`LaunchError`
naming the file and the field (``nodes[1].module``).

A file without ``launch:`` is offered to the ``resolvers`` the caller passes to :func:`load`
(``refuel launch`` passes :func:`refuel_bringup.scenario.launch_description_from`, which turns a
scenario YAML into a :class:`LaunchDescription`): each is a :data:`Resolver`,
``(path: Path, doc: Any) -> LaunchDescription | None``. The resolvers are passed in, not looked
up here, because the scenario module builds on this one.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import sys
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml
from refuel_core.config_files import ConfigFileNotFoundError, candidate_dirs, config_file
from refuel_core.params import YamlFileError, load_yaml, read_yaml_file
from refuel_core.scenarios import embedded_scenario_path, embedded_scenarios
from refuel_graph.names import InvalidNameError, validate_node_name

#: Default time allowed for every node to appear and every waited-for topic to match [s].
DEFAULT_READY_TIMEOUT_S = 30.0
#: Default wait per stop stage (SIGINT, then SIGTERM, then SIGKILL) [s]: ROS 2 launch waits
#: 5 s after SIGINT before escalating (launch's ``sigterm_timeout`` default).
DEFAULT_STOP_TIMEOUT_S = 5.0
#: Default longest wall time without a new lockstep step before the launch ends as stalled [s]:
#: the sim re-sends a step every 0.5 s, and the slowest controller step is well under 1 s.
DEFAULT_STALL_TIMEOUT_S = 20.0
#: Module of the bag recorder: always stopped after the other nodes, so that the bag holds
#: everything they published.
RECORDER_MODULE = "refuel_recording.node"
#: File name ending of the launch files ``refuel launch NAME`` finds in the shipped config.
LAUNCH_SUFFIX = "_launch.yaml"
#: The package whose config/ holds the shipped launch files.
BRINGUP_PACKAGE = "refuel_bringup"
#: A ``params_file`` naming a package's shipped configuration: ``package://<package>/<file>``.
PACKAGE_URL_PREFIX = "package://"

_NODE_KEYS = frozenset(
    {
        "name",
        "module",
        "executable",
        "args",
        "params_file",
        "parameters",
        "remaps",
        "required",
        "ros_node",
        "env",
        "stop_last",
    }
)
_LAUNCH_KEYS = frozenset(
    {
        "name",
        "ready_timeout_s",
        "stop_timeout_s",
        "stall_timeout_s",
        "env",
        "wait_for_topics",
        "nodes",
    }
)


class LaunchError(ValueError):
    """A launch file that cannot be used; the message names the file and the field."""


@dataclass(frozen=True)
class NodeSpec:
    """One process of a launch (see the module docstring for the fields)."""

    name: str
    module: str | None = None
    executable: str | None = None
    args: tuple[str, ...] = ()
    params_file: Path | None = None
    parameters: tuple[tuple[str, Any], ...] = ()
    remaps: tuple[tuple[str, str], ...] = ()
    required: bool = False
    ros_node: bool = True
    env: tuple[tuple[str, str], ...] = ()
    stop_last: bool = False

    @property
    def stops_last(self) -> bool:
        """Whether the node is stopped after all the others (``stop_last`` or the recorder)."""
        return self.stop_last or self.module == RECORDER_MODULE

    def __post_init__(self) -> None:
        if (self.module is None) == (self.executable is None):
            raise LaunchError(f"node {self.name}: give exactly one of 'module' or 'executable'")
        try:
            validate_node_name(self.name)
        except (InvalidNameError, ValueError) as exc:
            raise LaunchError(f"node name {self.name!r}: {exc}") from None

    def command(self, python: str = sys.executable) -> list[str]:
        """argv: ``python -m MOD ARGS --ros-args -r __node:=NAME --params-file F -p .. -r ..``."""
        if self.module is not None:
            head = [python, "-m", self.module]
        else:
            assert self.executable is not None
            head = [_find_executable(self.executable, python)]
        ros: list[str] = ["--ros-args", "-r", f"__node:={self.name}"]
        if self.params_file is not None:
            ros += ["--params-file", str(self.params_file)]
        for key, value in self.parameters:
            ros += ["-p", f"{key}:={_yaml_scalar(value)}"]
        for src, dst in self.remaps:
            ros += ["-r", f"{src}:={dst}"]
        return head + list(self.args) + ros


@dataclass(frozen=True)
class LaunchDescription:
    """A parsed launch file (``source`` is where it came from, for messages)."""

    nodes: tuple[NodeSpec, ...]
    name: str = "launch"
    ready_timeout_s: float = DEFAULT_READY_TIMEOUT_S
    stop_timeout_s: float = DEFAULT_STOP_TIMEOUT_S
    env: tuple[tuple[str, str], ...] = ()
    wait_for_topics: tuple[str, ...] | None = None
    source: Path | None = None
    stall_timeout_s: float | None = DEFAULT_STALL_TIMEOUT_S

    def __post_init__(self) -> None:
        if not self.nodes:
            raise LaunchError(f"{self.source or self.name}: 'nodes' is empty")
        names = [n.name for n in self.nodes]
        dupes = sorted({n for n in names if names.count(n) > 1})
        if dupes:
            raise LaunchError(f"{self.source or self.name}: duplicate node names {dupes}")
        for label, value in (
            ("ready_timeout_s", self.ready_timeout_s),
            ("stop_timeout_s", self.stop_timeout_s),
        ):
            if not (math.isfinite(value) and value > 0):
                raise LaunchError(f"{self.source or self.name}: {label} must be > 0, got {value}")
        stall = self.stall_timeout_s
        if stall is not None and not (math.isfinite(stall) and stall > 0):
            raise LaunchError(
                f"{self.source or self.name}: stall_timeout_s must be > 0 or null, got {stall}"
            )


#: Turns a YAML file that is not a launch file (a scenario) into a launch description, or
#: answers None when the document is not its kind.
Resolver = Callable[[Path, Any], LaunchDescription | None]


def _yaml_scalar(value: Any) -> str:
    """A ``-p`` value that YAML reads back as ``value`` (JSON is a subset of YAML)."""
    if isinstance(value, str):
        return value if _reads_back(value) else json.dumps(value)
    return json.dumps(value)


def _reads_back(text: str) -> bool:
    try:
        return bool(load_yaml(text) == text)
    except yaml.YAMLError:
        return False


def _find_executable(name: str, python: str) -> str:
    venv_bin = Path(python).parent
    candidate = venv_bin / name
    if candidate.is_file() and os.access(candidate, os.X_OK):
        return str(candidate)
    found = shutil.which(name)
    if found is None:
        raise LaunchError(f"executable {name!r} not found on PATH or in {venv_bin.name}/")
    return found


def _err(where: str, field: str, problem: str) -> LaunchError:
    return LaunchError(f"launch file {where}: {field}: {problem}")


def _str_map(where: str, field: str, value: Any) -> tuple[tuple[str, str], ...]:
    if value is None:
        return ()
    if not isinstance(value, Mapping):
        raise _err(where, field, "expected a map")
    out = []
    for k, v in value.items():
        if not isinstance(k, str) or isinstance(v, dict | list) or v is None:
            raise _err(where, f"{field}.{k}", "expected a string key and a scalar value")
        out.append((k, v if isinstance(v, str) else json.dumps(v)))
    return tuple(out)


def _positive(where: str, field: str, value: Any, default: float) -> float:
    if value is None:
        return default
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise _err(where, field, f"expected a number of seconds, got {value!r}")
    if not (math.isfinite(value) and value > 0):
        raise _err(where, field, f"must be > 0, got {value!r}")
    return float(value)


def _params_file(where: str, field: str, base: Path, text: str) -> Path:
    """A node's parameter file: ``package://<package>/<file>`` is a package's shipped
    configuration (source tree or colcon ``share/``), anything else a path relative to the
    launch file's folder."""
    if text.startswith(PACKAGE_URL_PREFIX):
        package, _, filename = text[len(PACKAGE_URL_PREFIX) :].partition("/")
        if not package or not filename:
            raise _err(where, field, f"{text}: expected {PACKAGE_URL_PREFIX}<package>/<file>")
        try:
            return config_file(package, filename)
        except ConfigFileNotFoundError as exc:
            raise _err(where, field, str(exc)) from None
    path = (base / text).resolve()
    if not path.is_file():
        raise _err(where, field, f"{text} does not exist")
    return path


def _node(where: str, base: Path, index: int, raw: Any) -> NodeSpec:
    field = f"nodes[{index}]"
    if not isinstance(raw, Mapping):
        raise _err(where, field, "expected a map with at least 'name' and 'module'")
    unknown = sorted(set(raw) - _NODE_KEYS)
    if unknown:
        raise _err(where, f"{field}", f"unknown keys {unknown} (known: {sorted(_NODE_KEYS)})")
    name = raw.get("name")
    if not isinstance(name, str) or not name:
        raise _err(where, f"{field}.name", "required string")
    for key in ("module", "executable"):
        if key in raw and not (isinstance(raw[key], str) and raw[key]):
            raise _err(where, f"{field}.{key}", "expected a non-empty string")
    args = raw.get("args", [])
    if not isinstance(args, list) or not all(isinstance(a, str | int | float) for a in args):
        raise _err(where, f"{field}.args", "expected a list of strings")
    params_file = None
    if raw.get("params_file") is not None:
        if not isinstance(raw["params_file"], str):
            raise _err(where, f"{field}.params_file", "expected a path")
        params_file = _params_file(where, f"{field}.params_file", base, raw["params_file"])
    parameters = raw.get("parameters") or {}
    if not isinstance(parameters, Mapping) or not all(isinstance(k, str) for k in parameters):
        raise _err(where, f"{field}.parameters", "expected a map of name: value")
    remaps = _str_map(where, f"{field}.remaps", raw.get("remaps"))
    for flag in ("required", "ros_node", "stop_last"):
        if flag in raw and not isinstance(raw[flag], bool):
            raise _err(where, f"{field}.{flag}", "expected true or false")
    try:
        return NodeSpec(
            name=name,
            module=raw.get("module"),
            executable=raw.get("executable"),
            args=tuple(str(a) for a in args),
            params_file=params_file,
            parameters=tuple(parameters.items()),
            remaps=remaps,
            required=bool(raw.get("required", False)),
            ros_node=bool(raw.get("ros_node", True)),
            env=_str_map(where, f"{field}.env", raw.get("env")),
            stop_last=bool(raw.get("stop_last", False)),
        )
    except LaunchError as exc:
        raise _err(where, field, str(exc)) from None


def parse(doc: Any, source: Path) -> LaunchDescription:
    """Build a :class:`LaunchDescription` from a loaded YAML document."""
    where = str(source)
    if not isinstance(doc, Mapping) or not isinstance(doc.get("launch"), Mapping):
        raise LaunchError(f"launch file {where}: top level must be a 'launch:' map")
    body = doc["launch"]
    unknown = sorted(set(body) - _LAUNCH_KEYS)
    if unknown:
        raise _err(where, "launch", f"unknown keys {unknown} (known: {sorted(_LAUNCH_KEYS)})")
    nodes_raw = body.get("nodes")
    if not isinstance(nodes_raw, list) or not nodes_raw:
        raise _err(where, "launch.nodes", "expected a non-empty list of nodes")
    base = source.parent
    nodes = tuple(_node(where, base, i, n) for i, n in enumerate(nodes_raw))
    topics_raw = body.get("wait_for_topics")
    topics: tuple[str, ...] | None = None
    if topics_raw is not None:
        if not isinstance(topics_raw, list) or not all(
            isinstance(t, str) and t.startswith("/") for t in topics_raw
        ):
            raise _err(where, "launch.wait_for_topics", "expected a list of '/topic' names")
        topics = tuple(topics_raw)
    name = body.get("name", source.stem)
    if not isinstance(name, str):
        raise _err(where, "launch.name", "expected a string")
    try:
        return LaunchDescription(
            nodes=nodes,
            name=name,
            ready_timeout_s=_positive(
                where, "launch.ready_timeout_s", body.get("ready_timeout_s"),
                DEFAULT_READY_TIMEOUT_S,
            ),
            stop_timeout_s=_positive(
                where, "launch.stop_timeout_s", body.get("stop_timeout_s"), DEFAULT_STOP_TIMEOUT_S
            ),
            env=_str_map(where, "launch.env", body.get("env")),
            wait_for_topics=topics,
            source=source,
            stall_timeout_s=(
                None
                if "stall_timeout_s" in body and body["stall_timeout_s"] is None
                else _positive(
                    where, "launch.stall_timeout_s", body.get("stall_timeout_s"),
                    DEFAULT_STALL_TIMEOUT_S,
                )
            ),
        )
    except LaunchError as exc:
        raise LaunchError(f"launch file {where}: {exc}") from None


def shipped_config_dirs() -> list[Path]:
    """Folders holding refuel_bringup's shipped YAML: the source tree's ``config/`` (editable
    install) and, inside a ROS 2 workspace, ``share/refuel_bringup/config`` (the one lookup of
    :func:`refuel_core.config_files.candidate_dirs`)."""
    return [d for d in candidate_dirs(BRINGUP_PACKAGE) if d.is_dir()]


def _embedded_scenario(name: str) -> Path | None:
    candidate = embedded_scenario_path(name)
    return candidate if candidate.is_file() else None


def shipped_launch_names() -> list[str]:
    """Names ``refuel launch NAME`` accepts: shipped ``<name>_launch.yaml`` files and the
    embedded scenarios."""
    names = {p.name[: -len(LAUNCH_SUFFIX)] for d in shipped_config_dirs()
             for p in d.glob(f"*{LAUNCH_SUFFIX}")}
    names.update(embedded_scenarios())
    return sorted(names)


def resolve(name_or_path: str | Path) -> Path:
    """A launch/scenario file from a path, or from a name (``demo`` -> the shipped
    ``config/demo_launch.yaml``; a scenario name -> the embedded scenario YAML)."""
    path = Path(name_or_path)
    if path.exists() or path.suffix in (".yaml", ".yml") or len(path.parts) > 1:
        return path
    for folder in shipped_config_dirs():
        candidate = folder / f"{path.name}{LAUNCH_SUFFIX}"
        if candidate.is_file():
            return candidate
    scenario = _embedded_scenario(path.name)
    if scenario is not None:
        return scenario
    raise LaunchError(
        f"no launch file or scenario named {str(name_or_path)!r}; "
        f"known: {', '.join(shipped_launch_names()) or 'none'}"
    )


def load(path: str | Path, resolvers: Sequence[Resolver] = ()) -> LaunchDescription:
    """Read a launch (or, through one of ``resolvers``, scenario) YAML file, given by path or by
    name (see :func:`resolve`)."""
    source = resolve(path).resolve()
    try:
        doc = read_yaml_file(source)
    except YamlFileError as exc:
        raise LaunchError(f"launch file: {exc}") from None
    if isinstance(doc, Mapping) and "launch" in doc:
        return parse(doc, source)
    for resolver in resolvers:
        found = resolver(source, doc)
        if found is not None:
            if not isinstance(found, LaunchDescription):
                name = getattr(resolver, "__qualname__", repr(resolver))
                raise LaunchError(f"{name} returned {type(found).__name__}")
            return found
    raise LaunchError(f"{path} is neither a launch file ('launch:' map) nor a known scenario")
