"""refuel_sac_node is inference only: no torch, Stable-Baselines3 or Gymnasium, and only the
layers below it (DESIGN §1)."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

PACKAGE_DIR = Path(__file__).resolve().parent.parent / "refuel_sac_node"
#: The refuel packages this one may import.
ALLOWED_REFUEL = {
    "refuel_sac_node",
    "refuel_core",
    "refuel_graph",
    "refuel_msgs_py",
    "refuel_sim_node",
}
#: Learning frameworks that inference must never load.
TRAINING_MODULES = ("torch", "stable_baselines3", "gymnasium")


def _imports(tree: ast.AST) -> list[tuple[str, ast.AST]]:
    """(top-level module name, node) of every import in ``tree``."""
    out: list[tuple[str, ast.AST]] = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out.extend((alias.name.split(".")[0], node) for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            out.append((node.module.split(".")[0], node))
    return out


def _function_bodies(tree: ast.AST) -> set[int]:
    """ids of the import nodes that sit inside a function."""
    inside: set[int] = set()
    for fn in ast.walk(tree):
        if isinstance(fn, ast.FunctionDef | ast.AsyncFunctionDef):
            inside.update(id(n) for n in ast.walk(fn) if isinstance(n, ast.Import | ast.ImportFrom))
    return inside


def test_modules_import_only_allowed_packages_at_module_top() -> None:
    bad = []
    for path in sorted(PACKAGE_DIR.rglob("*.py")):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        nested = _function_bodies(tree)
        for name, node in _imports(tree):
            if name in TRAINING_MODULES:
                bad.append(f"{path.name}: imports {name}")
            elif name.startswith("refuel_") and name not in ALLOWED_REFUEL:
                bad.append(f"{path.name}: imports {name}")
            elif name.startswith("refuel_") and id(node) in nested:
                bad.append(f"{path.name}: imports {name} inside a function")
    assert not bad, bad


def test_the_node_loads_no_learning_framework() -> None:
    """Importing the node and every module in a fresh interpreter loads none of them."""
    code = (
        "import importlib, pkgutil, sys\n"
        "import refuel_sac_node, refuel_sac_node.node\n"
        "for info in pkgutil.walk_packages(refuel_sac_node.__path__, 'refuel_sac_node.'):\n"
        "    importlib.import_module(info.name)\n"
        "from refuel_sac_node.node import load_policy\n"
        "load_policy('')\n"
        f"print(sorted(m for m in {TRAINING_MODULES!r} if m in sys.modules))\n"
    )
    proc = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=240, check=False
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "[]", proc.stdout
