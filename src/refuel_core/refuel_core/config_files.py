"""Where a package's shipped configuration lives: the one way every part finds its YAML.

Two layouts are served:

* the source tree (``pip install -e .`` or a plain checkout): ``src/<package>/config/<file>``,
  beside the Python package ``src/<package>/<package>/``;
* a colcon install (``colcon build`` in a ROS 2 workspace, ament_python ``data_files``):
  ``<prefix>/share/<package>/config/<file>``, with ``<prefix>`` taken from ``AMENT_PREFIX_PATH``
  or derived from the module's ``<prefix>/lib/python3.X/site-packages/<package>/``.

The package is located with :func:`importlib.util.find_spec`, which does not run its code, so
looking up a node's YAML never imports the node.
"""

from __future__ import annotations

import importlib.util
import os
from pathlib import Path

#: Folder of a package's configuration files, in the source tree and under ``share/``.
CONFIG_DIR = "config"


class ConfigFileNotFoundError(FileNotFoundError):
    """A shipped configuration file is in none of the places a package's files can be."""


def _package_dir(package: str) -> Path | None:
    spec = importlib.util.find_spec(package)
    if spec is None or spec.origin is None:
        return None
    return Path(spec.origin).resolve().parent


def candidate_dirs(package: str) -> list[Path]:
    """Folders that may hold ``package``'s configuration, most specific first."""
    dirs: list[Path] = []
    module_dir = _package_dir(package)
    if module_dir is not None:
        # Source tree: src/<package>/<package>/ -> src/<package>/config
        dirs.append(module_dir.parent / CONFIG_DIR)
        # colcon: <prefix>/lib/python3.X/site-packages/<package> -> <prefix>/share/<package>/config
        if len(module_dir.parents) >= 4:
            dirs.append(module_dir.parents[3] / "share" / package / CONFIG_DIR)
    for prefix in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep):
        if prefix:
            dirs.append(Path(prefix) / "share" / package / CONFIG_DIR)
    return dirs


def config_file(package: str, filename: str) -> Path:
    """The shipped file ``filename`` of ``package`` (for example ``("refuel_ampc_node",
    "ampc_node.yaml")``); raises :class:`ConfigFileNotFoundError` naming every place looked in."""
    dirs = candidate_dirs(package)
    for folder in dirs:
        path = folder / filename
        if path.is_file():
            return path
    looked = ", ".join(str(d) for d in dirs) or "(package not installed)"
    raise ConfigFileNotFoundError(f"{package}: no {filename} in {looked}")


def node_config_file(package: str, node: str) -> Path:
    """The YAML a node reads by default: ``config_file(package, f"{node}.yaml")``."""
    return config_file(package, f"{node}.yaml")
