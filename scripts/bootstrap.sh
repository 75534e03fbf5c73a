#!/usr/bin/env bash
# One-step set-up on a fresh machine: a Python 3.11 virtual environment in .venv with refuel
# installed editable (every package under src/ and msgs_py/) plus the test tools.
# Idempotent: a second run only checks that everything is installed.
# Set REFUEL_EXTRAS=all to add the benchmark peers (do-mpc, CasADi) and Ray.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PYTHON:-python3.11}
command -v "$PY" >/dev/null 2>&1 || PY=python3
if ! "$PY" -c 'import sys; sys.exit(sys.version_info[:2] != (3, 11))'; then
  echo "refuel needs Python 3.11 (found $("$PY" --version 2>&1)); set PYTHON=/path/to/python3.11" >&2
  exit 2
fi
[ -x .venv/bin/python ] || "$PY" -m venv .venv
extras="dev${REFUEL_EXTRAS:+,$REFUEL_EXTRAS}"
stamp=".venv/.refuel-installed-$(cat pyproject.toml | sha1sum | cut -c1-12)-$extras"
if [ ! -f "$stamp" ]; then
  .venv/bin/python -m pip install --quiet --upgrade pip
  # torch is pinned (2.13.0, CPU build) in pyproject.toml: an unpinned torch pulls a CUDA build.
  .venv/bin/python -m pip install --quiet -e ".[$extras]"
  touch "$stamp"
fi
# The example plug-in controller (entry point example_p; its tests are in pytest's testpaths),
# editable; --no-deps: refuel is installed above and must not be re-resolved.
if ! .venv/bin/python -c 'import importlib.metadata as m; m.distribution("refuel-example-controller")' \
    >/dev/null 2>&1; then
  .venv/bin/python -m pip install --quiet --no-deps -e examples/refuel_example_controller
fi
# Compile the receiver's state equations once (Numba caches the machine code beside
# refuel_sim_node/rigid_body_equations.py): without this the first node processes of a run would
# each spend several seconds compiling at start-up. A no-op (under a second) once cached.
.venv/bin/python -c "from refuel_sim_node.rigid_body_model import RigidBodyModel; RigidBodyModel()"
# The same for the hose-drogue's RATTLE kernels and the wind field's (beside their modules).
.venv/bin/python -c "from refuel_drogue_node.hose_kernels import compile_kernels; compile_kernels()
from refuel_core.wind.kernels import compile_kernels as wind; wind()"
