"""The AMPC package is a product package: its modules import one another without a cycle,
import refuel packages only at module top, and never reach the upper layers (mission,
evaluation, recording, CLI) or the other controllers; its studies live in experiments/ampc."""

from __future__ import annotations

import ast
from pathlib import Path

import refuel_ampc_node

PACKAGE = "refuel_ampc_node"
PACKAGE_DIR = Path(refuel_ampc_node.__file__).resolve().parent
#: Packages a node package may import (DESIGN §1: dependencies run one way).
ALLOWED_REFUEL = {"refuel_core", "refuel_graph", "refuel_msgs_py", "refuel_sim_node",
                  "refuel_drogue_node", PACKAGE}
#: The study tools that moved out of the package.
STUDY_MODULES = {"diagnose", "tune", "sensitivity", "identify_drogue", "tracking_probe",
                 "evaluate_docking"}


def _modules() -> dict[str, ast.Module]:
    return {p.stem: ast.parse(p.read_text(encoding="utf-8"), str(p))
            for p in sorted(PACKAGE_DIR.glob("*.py")) if p.stem != "__init__"}


def _imported(node: ast.AST) -> list[str]:
    if isinstance(node, ast.Import):
        return [a.name for a in node.names]
    if isinstance(node, ast.ImportFrom) and node.module is not None and node.level == 0:
        # ``from refuel_ampc_node import qp`` imports the module refuel_ampc_node.qp.
        if node.module == PACKAGE:
            return [f"{PACKAGE}.{a.name}" for a in node.names]
        return [node.module]
    return []


def _top_level_imports(tree: ast.Module) -> list[str]:
    return [name for stmt in tree.body for name in _imported(stmt)]


def test_no_refuel_import_inside_a_function_or_class() -> None:
    late = []
    for name, tree in _modules().items():
        top = {id(stmt) for stmt in tree.body}
        for node in ast.walk(tree):
            if id(node) in top:
                continue
            late += [(name, m) for m in _imported(node) if m.startswith("refuel")]
    assert late == []


def test_only_allowed_refuel_packages_are_imported() -> None:
    bad = [(name, m) for name, tree in _modules().items() for m in _top_level_imports(tree)
           if m.startswith("refuel") and m.split(".")[0] not in ALLOWED_REFUEL]
    assert bad == []
    assert not any(m.startswith("experiments") for tree in _modules().values()
                   for m in _top_level_imports(tree))


def test_module_imports_have_no_cycle() -> None:
    modules = _modules()
    graph = {name: {m.split(".")[1] for m in _top_level_imports(tree)
                    if m.startswith(PACKAGE + ".") and m.split(".")[1] in modules}
             for name, tree in modules.items()}
    state: dict[str, int] = {}
    cycles: list[list[str]] = []

    def visit(node: str, path: list[str]) -> None:
        state[node] = 1
        for nxt in sorted(graph[node]):
            if state.get(nxt) == 1:
                cycles.append([*path[path.index(nxt):], nxt])
            elif nxt not in state:
                visit(nxt, [*path, nxt])
        state[node] = 2

    for name in sorted(graph):
        if name not in state:
            visit(name, [name])
    assert cycles == []


def test_the_study_tools_and_results_are_not_in_the_package() -> None:
    assert STUDY_MODULES.isdisjoint(_modules())
    assert not (PACKAGE_DIR.parent / "results").exists()
