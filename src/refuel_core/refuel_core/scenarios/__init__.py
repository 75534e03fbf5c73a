"""The embedded scenarios (YAML files in this folder) and loading them by name."""

from __future__ import annotations

from importlib import resources
from pathlib import Path

from refuel_core.scenario import ScenarioParams, load_scenario_file


def embedded_scenario_path(name: str) -> Path:
    """Path of the embedded scenario ``name`` (``refuel_bringup/scenarios/NAME.yaml``)."""
    return Path(str(resources.files(__name__).joinpath(f"{name}.yaml")))


def embedded_scenarios() -> list[str]:
    """Names of the embedded scenarios."""
    return sorted(p.stem for p in embedded_scenario_path("default").parent.glob("*.yaml"))


def resolve_scenario(name_or_path: str) -> Path:
    """A scenario YAML path from an embedded name or a path; ValueError naming the choices."""
    path = Path(name_or_path)
    if path.suffix in (".yaml", ".yml"):
        if not path.is_file():
            raise ValueError(f"scenario file {path} does not exist")
        return path
    candidate = embedded_scenario_path(name_or_path)
    if not candidate.is_file():
        names = ", ".join(embedded_scenarios())
        raise ValueError(f"unknown scenario {name_or_path!r}; embedded: {names}")
    return candidate


def load_scenario(name_or_path: str, overrides: tuple[str, ...] = ()) -> ScenarioParams:
    """Load an embedded scenario by name, or a scenario YAML by path, with overrides."""
    return load_scenario_file(resolve_scenario(name_or_path), overrides)
