"""refuel_baseline_node imports only the layers below it (DESIGN §1), always at module top."""

from __future__ import annotations

import ast
from pathlib import Path

PACKAGE_DIR = Path(__file__).resolve().parent.parent / "refuel_baseline_node"
#: The refuel packages this one may import.
ALLOWED_REFUEL = {
    "refuel_baseline_node",
    "refuel_core",
    "refuel_graph",
    "refuel_msgs_py",
    "refuel_sim_node",
}


def test_modules_import_only_allowed_packages_at_module_top() -> None:
    bad = []
    for path in sorted(PACKAGE_DIR.rglob("*.py")):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        nested = {
            id(n)
            for fn in ast.walk(tree)
            if isinstance(fn, ast.FunctionDef | ast.AsyncFunctionDef)
            for n in ast.walk(fn)
        }
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                names = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names = [node.module]
            else:
                continue
            for top in (name.split(".")[0] for name in names):
                if top.startswith("refuel_") and top not in ALLOWED_REFUEL:
                    bad.append(f"{path.name}: imports {top}")
                elif top.startswith("refuel_") and id(node) in nested:
                    bad.append(f"{path.name}: imports {top} inside a function")
    assert not bad, bad
