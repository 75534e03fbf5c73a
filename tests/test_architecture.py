"""The package architecture, checked by a static scan of the source (DESIGN §1).

Nothing here imports the product: every rule is read from the abstract syntax trees of the files
under ``src/`` and ``msgs_py/`` and from each package's ``package.xml``, so a module that fails to
import, or an import hidden inside a function, cannot slip past. The rules (docs/dependencies.md
explains them for package authors):

* An *edge* is every ``import``/``from ... import`` anywhere in a file: at module level, inside
  functions and classes, under ``if TYPE_CHECKING:`` (a design dependency even if it never runs)
  and inside ``try``. ``importlib.import_module("x.y")`` / ``__import__("x.y")`` with a literal
  name, and any other string literal that spells an existing refuel module (``"pkg.mod"`` or
  ``"pkg.mod:attr"``, the forms used for ``python -m`` launches, command tables and plug-ins),
  count too. ``from pkg import name`` is an edge to ``pkg.name`` when that is a module, else to
  ``pkg``; the implicit import of parent packages is not an edge for cycles (Python initialises a
  parent before its children), but it is followed for the no-transport rule below.
* No cycle among modules (within a package too) and none among packages.
* Packages depend downward only, along the layers of DESIGN §1 (:data:`LAYERS`).
* Every ``package.xml`` declares, as ``exec_depend``/``depend``, exactly the refuel packages its
  code (the Python package, ``launch/`` and ``scripts/``) uses, plus ``refuel_msgs`` exactly when
  the code uses refuel message types (imports ``refuel_msgs_py.gen.refuel_msgs``, or spells a
  ``refuel_msgs/...`` type name), plus exactly the rosdep keys of its third-party imports
  (:data:`ROSDEP_KEYS`; the standard library is ``sys.stdlib_module_names``). A third-party import
  guarded by ``try: ... except ImportError``, or of a distribution that only pyproject's optional
  extras list (``.[all]``: do-mpc, casadi, ray), is optional: it must be mapped, and is not
  declared.
* Tests in a package's ``test/`` import only that package, its declared dependencies and
  third-party modules declared as ``exec_depend`` or ``test_depend``; ``test_depend`` lists
  exactly those extra keys plus ``python3-pytest``.
* Nothing under ``src/`` or ``msgs_py/`` imports ``experiments``.
* The ROS-free cores import no transport: no module of a core package, other than ``node.py``,
  ``*_node.py`` and ``benchmarks*``, reaches a transport module through the import graph.
"""

from __future__ import annotations

import ast
import json
import re
import sys
import tomllib
import xml.etree.ElementTree as ET
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PACKAGE_ROOTS = ("src", "msgs_py")
DOC = ROOT / "docs" / "dependencies.md"

# Import name (the first dotted component) -> rosdep key. PyPI-only packages, or packages whose
# pinned version no Debian/Ubuntu release ships, use rosdep's pip-key convention python3-<name>-pip.
ROSDEP_KEYS: dict[str, str] = {
    "numpy": "python3-numpy",
    "scipy": "python3-scipy",
    "yaml": "python3-yaml",
    "matplotlib": "python3-matplotlib",
    "pytest": "python3-pytest",
    "hypothesis": "python3-hypothesis",
    "setuptools": "python3-setuptools",
    "cyclonedds": "python3-cyclonedds-pip",
    "jsbsim": "python3-jsbsim-pip",
    "rosbags": "python3-rosbags-pip",
    "mcap": "python3-mcap-pip",
    "mcap_ros2": "python3-mcap-ros2-support-pip",
    "clarabel": "python3-clarabel-pip",
    "daqp": "python3-daqp-pip",
    "qpsolvers": "python3-qpsolvers-pip",
    "osqp": "python3-osqp-pip",
    "torch": "python3-torch-pip",
    "stable_baselines3": "python3-stable-baselines3-pip",
    "gymnasium": "python3-gymnasium-pip",
    "skfuzzy": "python3-scikit-fuzzy-pip",
    "numba": "python3-numba-pip",
    "threadpoolctl": "python3-threadpoolctl-pip",
    "tqdm": "python3-tqdm-pip",
    "zstandard": "python3-zstandard",
    "lz4": "python3-lz4",
    "do_mpc": "python3-do-mpc-pip",
    "casadi": "python3-casadi-pip",
    "ray": "python3-ray-pip",
    # ROS 2 packages, used only by the ROS launch files (their rosdep key is the package name).
    "launch": "launch",
    "launch_ros": "launch_ros",
    "ament_index_python": "ament_index_python",
}

# DESIGN §1, bottom to top. A package may use packages of lower layers, and, within a layer, only
# the pairs in SAME_LAYER_USES.
LAYERS: tuple[tuple[str, ...], ...] = (
    ("refuel_core", "refuel_msgs"),
    ("refuel_msgs_py",),
    ("refuel_graph",),
    (
        "refuel_sim_node",
        "refuel_drogue_node",
        "refuel_ampc_node",
        "refuel_baseline_node",
        "refuel_sac_node",
    ),
    ("refuel_sac_training",),
    ("refuel_mission",),
    ("refuel_recording", "refuel_evaluation"),
    ("refuel_bringup",),
)
SAME_LAYER_USES = {
    ("refuel_drogue_node", "refuel_sim_node"),
    ("refuel_sac_node", "refuel_drogue_node"),
    ("refuel_sac_node", "refuel_sim_node"),
    # The controllers' prediction and inversion models are built from the plant's one parameter
    # source and rigid-body model (DESIGN §3: never a second copy of the numbers).
    ("refuel_ampc_node", "refuel_sim_node"),
    ("refuel_baseline_node", "refuel_sim_node"),
    # Evaluation reads the bags that recording writes.
    ("refuel_evaluation", "refuel_recording"),
}
INTERFACE_PACKAGE = "refuel_msgs"
INTERFACE_MODULE = "refuel_msgs_py.gen.refuel_msgs"
INTERFACE_TYPE_NAME = re.compile(r"^refuel_msgs/(msg/)?[A-Z]\w*$")
ALWAYS_TEST_DEPENDS = {"python3-pytest"}

CORE_PACKAGES = (
    "refuel_core",
    "refuel_sim_node",
    "refuel_drogue_node",
    "refuel_sac_node",
    "refuel_ampc_node",
    "refuel_baseline_node",
)
TRANSPORT = ("cyclonedds", "rosbags", "mcap", "mcap_ros2", "refuel_graph", "refuel_msgs_py")

MODULE_REFERENCE = re.compile(r"^(refuel_\w+(?:\.\w+)+)(?::\w+(?:\.\w+)*)?$")
IMPORT_ERRORS = {"ImportError", "ModuleNotFoundError", "Exception", "BaseException"}


@dataclass(frozen=True)
class Edge:
    """One use of ``target`` (a module or a top-level name) at ``file:line``."""

    source: str
    target: str
    path: Path
    line: int
    optional: bool = False

    @property
    def top(self) -> str:
        return self.target.split(".", 1)[0]

    @property
    def where(self) -> str:
        return f"{self.path.relative_to(ROOT)}:{self.line}"


@dataclass
class Package:
    name: str
    root: Path
    build_type: str
    exec_depends: set[str]
    test_depends: set[str]
    modules: dict[str, Path] = field(default_factory=dict)  # importable module -> file
    extra_code: dict[str, Path] = field(default_factory=dict)  # launch/, scripts/ -> file
    tests: dict[str, Path] = field(default_factory=dict)


def _module_name(package_root: Path, path: Path) -> str:
    parts = list(path.relative_to(package_root).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _python_files(folder: Path) -> Iterator[Path]:
    if folder.is_dir():
        yield from sorted(p for p in folder.rglob("*.py") if "__pycache__" not in p.parts)


@cache
def packages() -> dict[str, Package]:
    found: dict[str, Package] = {}
    for top in PACKAGE_ROOTS:
        for xml in sorted((ROOT / top).glob("*/package.xml")):
            tree = ET.parse(xml).getroot()
            name = (tree.findtext("name") or "").strip()
            build_type = (tree.findtext("export/build_type") or "").strip()
            execs = {
                (e.text or "").strip() for t in ("exec_depend", "depend") for e in tree.iter(t)
            }
            tests = {(e.text or "").strip() for e in tree.iter("test_depend")}
            pkg = Package(name, xml.parent, build_type, execs, tests)
            for path in _python_files(xml.parent / name):
                pkg.modules[_module_name(xml.parent, path)] = path
            for sub in ("launch", "scripts"):
                for path in _python_files(xml.parent / sub):
                    pkg.extra_code[f"{name}/{path.relative_to(xml.parent)}"] = path
            for path in _python_files(xml.parent / "test"):
                pkg.tests[f"{name}/{path.relative_to(xml.parent)}"] = path
            found[name] = pkg
    return found


@cache
def all_modules() -> dict[str, Path]:
    return {m: p for pkg in packages().values() for m, p in pkg.modules.items()}


def _is_package_module(module: str) -> bool:
    path = all_modules().get(module)
    return path is not None and path.name == "__init__.py"


def _resolve(module: str, level: int, name: str | None) -> str:
    if level == 0:
        return name or ""
    base = module.split(".")
    if not _is_package_module(module):
        base = base[:-1]
    if level > 1:
        base = base[: len(base) - (level - 1)]
    return ".".join(base + ([name] if name else []))


def _docstring_nodes(tree: ast.AST) -> set[int]:
    ids: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Module | ast.ClassDef | ast.FunctionDef | ast.AsyncFunctionDef):
            body = node.body
            if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant):
                ids.add(id(body[0].value))
    return ids


def _optional_import_nodes(tree: ast.AST) -> set[int]:
    """Import statements inside a ``try`` whose handlers catch an import error."""
    ids: set[int] = set()
    for node in ast.walk(tree):
        if not isinstance(node, ast.Try):
            continue
        caught: set[str] = set()
        for handler in node.handlers:
            types = handler.type
            if types is None:  # a bare ``except:``
                caught.add("BaseException")
                continue
            elts = types.elts if isinstance(types, ast.Tuple) else [types]
            caught |= {e.id for e in elts if isinstance(e, ast.Name)}
        if caught & IMPORT_ERRORS:
            for stmt in node.body:
                ids |= {id(n) for n in ast.walk(stmt) if isinstance(n, ast.Import | ast.ImportFrom)}
    return ids


def _known_module_prefix(dotted: str) -> str | None:
    parts = dotted.split(".")
    for end in range(len(parts), 0, -1):
        candidate = ".".join(parts[:end])
        if candidate in all_modules():
            return candidate
    return None


@cache
def edges_of(source: str, path: Path) -> tuple[Edge, ...]:
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    docstrings = _docstring_nodes(tree)
    optional = _optional_import_nodes(tree)
    modules = all_modules()
    found: list[Edge] = []
    for node in ast.walk(tree):
        is_optional = id(node) in optional
        if isinstance(node, ast.Import):
            for alias in node.names:
                found.append(Edge(source, alias.name, path, node.lineno, is_optional))
        elif isinstance(node, ast.ImportFrom):
            base = _resolve(source, node.level, node.module)
            for alias in node.names:
                candidate = f"{base}.{alias.name}"
                target = candidate if candidate in modules else base
                found.append(Edge(source, target, path, node.lineno, is_optional))
        elif isinstance(node, ast.Call):
            func = node.func
            fname = func.attr if isinstance(func, ast.Attribute) else getattr(func, "id", "")
            if fname in {"import_module", "__import__"} and node.args:
                arg = node.args[0]
                if isinstance(arg, ast.Constant) and isinstance(arg.value, str):
                    found.append(Edge(source, arg.value, path, node.lineno))
        elif isinstance(node, ast.JoinedStr) and node.values:
            # f"refuel_pkg.sub.{name}": a use of the longest module the fixed prefix names.
            head = node.values[0]
            if isinstance(head, ast.Constant) and isinstance(head.value, str):
                prefix = head.value.rstrip(".")
                if prefix.startswith("refuel_") and re.fullmatch(r"[\w.]+", prefix):
                    prefixed = _known_module_prefix(prefix)
                    if prefixed is not None:
                        found.append(Edge(source, prefixed, path, node.lineno))
        elif (
            isinstance(node, ast.Constant)
            and isinstance(node.value, str)
            and id(node) not in docstrings
        ):
            match = MODULE_REFERENCE.match(node.value)
            if match:
                referenced = _known_module_prefix(match.group(1))
                if referenced is not None:
                    found.append(Edge(source, referenced, path, node.lineno))
            elif INTERFACE_TYPE_NAME.match(node.value):
                found.append(Edge(source, INTERFACE_PACKAGE, path, node.lineno))
    unique = {(e.target, e.line): e for e in reversed(found) if e.target and e.target != source}
    return tuple(sorted(unique.values(), key=lambda e: (e.line, e.target)))


def package_edges(pkg: Package, *, tests: bool = False) -> list[Edge]:
    files = pkg.tests if tests else {**pkg.modules, **pkg.extra_code}
    return [e for name, path in files.items() for e in edges_of(name, path)]


def _classify(top: str) -> str:
    if top in packages() or top.startswith("refuel_"):
        return "refuel"
    if top == "experiments":
        return "experiments"
    if top in sys.stdlib_module_names or top == "__future__":
        return "stdlib"
    return "third_party"


def _uses_interface(edges: Iterable[Edge]) -> list[Edge]:
    return [
        e
        for e in edges
        if e.target == INTERFACE_MODULE or e.target.startswith(INTERFACE_MODULE + ".")
    ]


@cache
def optional_extra_imports() -> frozenset[str]:
    """Import names of the distributions only in pyproject's optional extra ``.[all]``.

    package.xml has no optional dependencies, so these are not declared; code imports them only
    where the feature is asked for (and says so when they are missing)."""
    project = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]

    def names(requirements: Iterable[str]) -> set[str]:
        return {re.split(r"[\s<>=!~;\[]", r, maxsplit=1)[0].replace("-", "_") for r in requirements}

    extras = names(project.get("optional-dependencies", {}).get("all", []))
    return frozenset(extras - names(project.get("dependencies", [])))


def required_depends(pkg: Package) -> dict[str, list[Edge]]:
    """rosdep key or package name -> the edges that need it (first one per file suffices)."""
    need: dict[str, list[Edge]] = {}
    edges = package_edges(pkg)
    for edge in edges:
        kind = _classify(edge.top)
        if kind == "refuel" and edge.top != pkg.name:
            need.setdefault(edge.top, []).append(edge)
        elif (
            kind == "third_party"
            and not edge.optional
            and edge.top in ROSDEP_KEYS
            and edge.top not in optional_extra_imports()
        ):
            need.setdefault(ROSDEP_KEYS[edge.top], []).append(edge)
    interface = _uses_interface(edges)
    if interface and pkg.name != INTERFACE_PACKAGE:
        need.setdefault(INTERFACE_PACKAGE, []).extend(interface)
    if pkg.name == "refuel_msgs_py":
        # The message layer generates and serves the refuel_msgs types from its .msg files.
        need.setdefault(INTERFACE_PACKAGE, [])
    return need


def python_packages() -> list[Package]:
    return [p for p in packages().values() if p.build_type == "ament_python"]


def _ids(pkgs: Iterable[Package]) -> list[str]:
    return [p.name for p in pkgs]


# -- cycles ------------------------------------------------------------------------------------


def _strongly_connected(graph: dict[str, set[str]]) -> list[list[str]]:
    """Tarjan's algorithm, iterative; components of more than one node or with a self-loop."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    on_stack: set[str] = set()
    stack: list[str] = []
    result: list[list[str]] = []
    counter = 0
    for start in sorted(graph):
        if start in index:
            continue
        work: list[tuple[str, Iterator[str]]] = [(start, iter(sorted(graph.get(start, ()))))]
        index[start] = low[start] = counter
        counter += 1
        stack.append(start)
        on_stack.add(start)
        while work:
            node, children = work[-1]
            advanced = False
            for child in children:
                if child not in index:
                    index[child] = low[child] = counter
                    counter += 1
                    stack.append(child)
                    on_stack.add(child)
                    work.append((child, iter(sorted(graph.get(child, ())))))
                    advanced = True
                    break
                if child in on_stack:
                    low[node] = min(low[node], index[child])
            if advanced:
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[node])
            if low[node] == index[node]:
                component = []
                while True:
                    member = stack.pop()
                    on_stack.discard(member)
                    component.append(member)
                    if member == node:
                        break
                if len(component) > 1 or node in graph.get(node, ()):
                    result.append(sorted(component))
    return result


def _cycle_in(component: list[str], graph: dict[str, set[str]], start: str) -> list[str]:
    """A shortest cycle through ``start`` inside the component (breadth-first)."""
    members = set(component)
    parents: dict[str, str] = {}
    frontier = [start]
    while frontier:
        following: list[str] = []
        for node in frontier:
            for child in sorted(graph.get(node, set()) & members):
                if child == start:
                    path = [node]
                    while path[-1] != start:
                        path.append(parents[path[-1]])
                    return [*reversed(path), start]
                if child not in parents:
                    parents[child] = node
                    following.append(child)
        frontier = following
    return [start, start]


def _describe_cycles(graph: dict[str, set[str]], evidence: dict[tuple[str, str], Edge]) -> str:
    lines = []
    for component in _strongly_connected(graph):
        seen: set[frozenset[tuple[str, str]]] = set()
        for start in component:  # one shortest cycle through every member, each shown once
            cycle = _cycle_in(component, graph, start)
            hops = list(zip(cycle, cycle[1:], strict=False))
            if frozenset(hops) in seen:
                continue
            seen.add(frozenset(hops))
            where = [f"{a} -> {b} ({evidence[a, b].where})" for a, b in hops]
            lines.append(" -> ".join(cycle) + "\n    " + "\n    ".join(where))
    return "\n".join(lines)


def test_no_module_cycles() -> None:
    modules = all_modules()
    graph: dict[str, set[str]] = {m: set() for m in modules}
    evidence: dict[tuple[str, str], Edge] = {}
    for pkg in python_packages():
        for module, path in pkg.modules.items():
            for edge in edges_of(module, path):
                if edge.target in modules:
                    graph[module].add(edge.target)
                    evidence.setdefault((module, edge.target), edge)
    report = _describe_cycles(graph, evidence)
    assert not report, f"import cycles between modules:\n{report}"


def test_no_package_cycles() -> None:
    graph: dict[str, set[str]] = {p.name: set() for p in packages().values()}
    evidence: dict[tuple[str, str], Edge] = {}
    for pkg in python_packages():
        for key, uses in required_depends(pkg).items():
            if key in graph and uses:
                graph[pkg.name].add(key)
                evidence.setdefault((pkg.name, key), uses[0])
    report = _describe_cycles(graph, evidence)
    assert not report, f"import cycles between packages:\n{report}"


def _layer_of(name: str) -> int | None:
    for rank, layer in enumerate(LAYERS):
        if name in layer:
            return rank
    return None


def test_every_package_has_a_layer() -> None:
    unknown = sorted(p.name for p in packages().values() if _layer_of(p.name) is None)
    assert not unknown, f"packages missing from LAYERS in {Path(__file__).name}: {unknown}"


@pytest.mark.parametrize("pkg", python_packages(), ids=_ids(python_packages()))
def test_package_depends_downward(pkg: Package) -> None:
    own = _layer_of(pkg.name)
    wrong = []
    for key, uses in sorted(required_depends(pkg).items()):
        other = _layer_of(key)
        if own is None or other is None or not uses:
            continue
        if other > own or (other == own and (pkg.name, key) not in SAME_LAYER_USES):
            wrong += [f"{e.where}: {e.source} uses {e.target}" for e in uses]
    assert not wrong, f"{pkg.name} uses a package at or above its layer:\n" + "\n".join(wrong)


# -- package.xml -------------------------------------------------------------------------------


def _first_per_file(uses: list[Edge]) -> str:
    seen: dict[Path, Edge] = {}
    for edge in uses:
        seen.setdefault(edge.path, edge)
    return ", ".join(f"{e.where} ({e.target})" for e in seen.values())


@pytest.mark.parametrize("pkg", python_packages(), ids=_ids(python_packages()))
def test_package_xml_declares_exactly_what_the_code_imports(pkg: Package) -> None:
    need = required_depends(pkg)
    undeclared = sorted(set(need) - pkg.exec_depends)
    unused = sorted(pkg.exec_depends - set(need))
    problems = [f"undeclared {key}: {_first_per_file(need[key])}" for key in undeclared]
    problems += [f"declared but not imported: {key}" for key in unused]
    assert not problems, f"{pkg.root.relative_to(ROOT)}/package.xml:\n" + "\n".join(problems)


@pytest.mark.parametrize("pkg", python_packages(), ids=_ids(python_packages()))
def test_package_tests_declare_their_imports(pkg: Package) -> None:
    allowed_refuel = {pkg.name} | {k for k in pkg.exec_depends if k.startswith("refuel_")}
    extra_keys: dict[str, list[Edge]] = {}
    problems = []
    for edge in package_edges(pkg, tests=True):
        kind = _classify(edge.top)
        if kind == "refuel" and edge.top not in allowed_refuel:
            problems.append(
                f"{edge.where}: {edge.target} is not a dependency of {pkg.name} "
                "(cross-package tests live in the root tests/)"
            )
        elif kind == "third_party" and edge.top in ROSDEP_KEYS:
            key = ROSDEP_KEYS[edge.top]
            if key not in pkg.exec_depends:
                extra_keys.setdefault(key, []).append(edge)
    expected = set(extra_keys) | ALWAYS_TEST_DEPENDS
    problems += [
        f"undeclared test_depend {k}: {_first_per_file(extra_keys[k])}"
        for k in sorted(expected - pkg.test_depends)
    ]
    problems += [f"test_depend not used: {k}" for k in sorted(pkg.test_depends - expected)]
    assert not problems, f"{pkg.root.relative_to(ROOT)}:\n" + "\n".join(problems)


def test_every_third_party_import_has_a_rosdep_key() -> None:
    unmapped = []
    for pkg in python_packages():
        for edge in package_edges(pkg) + package_edges(pkg, tests=True):
            if _classify(edge.top) == "third_party" and edge.top not in ROSDEP_KEYS:
                unmapped.append(f"{edge.where}: {edge.target}")
    assert not unmapped, "third-party imports with no rosdep key in ROSDEP_KEYS:\n" + "\n".join(
        unmapped
    )


def test_refuel_imports_name_known_packages() -> None:
    unknown = []
    for pkg in python_packages():
        for edge in package_edges(pkg) + package_edges(pkg, tests=True):
            if _classify(edge.top) == "refuel" and edge.top not in packages():
                unknown.append(f"{edge.where}: {edge.target}")
    assert not unknown, "imports of refuel packages that do not exist:\n" + "\n".join(unknown)


def test_product_never_imports_experiments() -> None:
    bad = []
    for pkg in python_packages():
        for edge in package_edges(pkg) + package_edges(pkg, tests=True):
            if edge.top == "experiments":
                bad.append(f"{edge.where}: {edge.source} imports {edge.target}")
    assert not bad, "the product imports experiments/:\n" + "\n".join(bad)


def test_rosdep_key_table_is_documented() -> None:
    rows = re.findall(r"^\|\s*`([\w.]+)`\s*\|\s*`([\w-]+)`\s*\|", DOC.read_text(), re.MULTILINE)
    assert dict(rows) == ROSDEP_KEYS, f"{DOC.relative_to(ROOT)} and ROSDEP_KEYS disagree"


# -- the cores import no transport -------------------------------------------------------------


def _is_core_module(module: str) -> bool:
    leaf = module.rsplit(".", 1)[-1]
    return not (leaf == "node" or leaf.endswith("_node") or leaf.startswith("benchmarks"))


def _parents(module: str) -> list[str]:
    parts = module.split(".")
    return [".".join(parts[:end]) for end in range(1, len(parts))]


def test_cores_import_no_transport() -> None:
    """DESIGN §1: what a core module loads, directly or through others, is free of DDS/bags."""
    modules = all_modules()
    found = {}
    for pkg_name in CORE_PACKAGES:
        pkg = packages().get(pkg_name)
        if pkg is None:
            continue
        for start in sorted(m for m in pkg.modules if _is_core_module(m)):
            via: dict[str, Edge | None] = {start: None}
            queue = [start]
            while queue:
                module = queue.pop(0)
                implicit = [Edge(module, p, modules[module], 0) for p in _parents(module)]
                for edge in [*edges_of(module, modules[module]), *implicit]:
                    if edge.top in TRANSPORT:
                        chain = [edge.where + f" {edge.target}"]
                        back = via[module]
                        while back is not None:
                            chain.append(back.where + f" {back.target}")
                            back = via[back.source]
                        found[start] = " <- ".join(chain)
                        queue = []
                        break
                    if edge.target in modules and edge.target not in via:
                        via[edge.target] = edge
                        queue.append(edge.target)
    report = "\n".join(f"{start}: {chain}" for start, chain in sorted(found.items()))
    assert not found, f"core modules reach a transport:\n{report}"


def test_colcon_meta_adds_no_dependencies() -> None:
    """package.xml is the one list of a package's dependencies; colcon.meta must not add more."""
    meta = json.loads((ROOT / "colcon.meta").read_text(encoding="utf-8"))
    extra = {
        name: opts["dependencies"]
        for name, opts in meta.get("names", {}).items()
        if "dependencies" in opts
    }
    assert not extra, f"colcon.meta lists dependencies (declare them in package.xml): {extra}"


def test_root_pytest_collects_every_package_test_folder() -> None:
    """Each package's test/ folder is in testpaths (else the root pytest silently skips it)."""
    config = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    options = config["tool"]["pytest"]["ini_options"]
    listed = {str(Path(p)) for p in options["testpaths"]}
    folders = {str(pkg.root.relative_to(ROOT) / "test") for pkg in python_packages() if pkg.tests}
    assert not folders - listed, f"test folders missing from testpaths: {sorted(folders - listed)}"
    assert "tests" in listed
    assert "--import-mode=importlib" in options["addopts"]


@pytest.mark.parametrize("pkg", python_packages(), ids=_ids(python_packages()))
def test_setup_py_declares_pytest_for_tests(pkg: Package) -> None:
    """ament_python's convention: ``tests_require=["pytest"]`` beside the test_depend."""
    tree = ast.parse((pkg.root / "setup.py").read_text(encoding="utf-8"))
    calls = [
        n
        for n in ast.walk(tree)
        if isinstance(n, ast.Call) and getattr(n.func, "id", "") == "setup"
    ]
    values = [
        ast.literal_eval(k.value) for c in calls for k in c.keywords if k.arg == "tests_require"
    ]
    assert values and "pytest" in values[0], f"{pkg.root.relative_to(ROOT)}/setup.py: tests_require"


def test_pyproject_installs_every_python_package() -> None:
    """The root editable install (non-ROS users) finds every ament_python package."""
    config = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    where = {str(Path(p)) for p in config["tool"]["setuptools"]["packages"]["find"]["where"]}
    roots = {str(pkg.root.relative_to(ROOT)) for pkg in python_packages()}
    assert not roots - where, f"missing from [tool.setuptools.packages.find] where: {roots - where}"
