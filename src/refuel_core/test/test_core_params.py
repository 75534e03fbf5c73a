"""Parameter dataclasses: YAML layout, overrides, validation naming the field at fault."""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass
from pathlib import Path

import pytest
from refuel_core.params import ParameterError, describe, load_params, param, parse_override


class Preset(enum.Enum):
    LIGHT = "light"
    SEVERE = "severe"


@dataclass(frozen=True)
class Inner:
    sigma_mps: float = param(3.0, "turbulence intensity [m/s]", low=0.0, high=20.0)
    preset: Preset = param(Preset.LIGHT, "turbulence preset")


@dataclass(frozen=True)
class Outer:
    dt_s: float = param(0.02, "control period [s]", low=1e-4, high=1.0)
    n_links: int = param(20, "number of hose links", low=2)
    name: str = param("sim", "label")
    lockstep: bool = param(True, "advance on command")
    offset_m: tuple[float, ...] = param([1.0, 2.0, 3.0], "offset [m]")
    wind: Inner = param(Inner(), "wind parameters")

    def __post_init__(self) -> None:
        if len(self.offset_m) != 3:
            raise ValueError("offset_m must have 3 elements")


def write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "p.yaml"
    path.write_text(text)
    return path


def test_defaults_file_and_overrides_in_order(tmp_path: Path) -> None:
    path = write(
        tmp_path,
        "/**:\n  ros__parameters:\n    dt_s: 0.05\n"
        "sim_node:\n  ros__parameters:\n    n_links: 30\n    wind: {sigma_mps: 1.5}\n",
    )
    p = load_params(Outer, "sim_node", params_file=path,
                    overrides=["dt_s:=0.01", "wind.preset:=severe"])
    assert p.dt_s == 0.01 and p.n_links == 30 and p.wind.sigma_mps == 1.5
    assert p.wind.preset is Preset.SEVERE and p.offset_m == (1.0, 2.0, 3.0)
    other = load_params(Outer, "other_node", params_file=path)
    assert other.dt_s == 0.05 and other.n_links == 20


@pytest.mark.parametrize(
    ("override", "field"),
    [
        ("dt_s:=-1.0", "dt_s"),
        ("dt_s:=.nan", "dt_s"),
        ("dt_s:=fast", "dt_s"),
        ("n_links:=2.5", "n_links"),
        ("lockstep:=3", "lockstep"),
        ("wind.sigma_mps:=50", "wind.sigma_mps"),
        ("wind.preset:=extreme", "wind.preset"),
        ("unknown:=1", "unknown"),
        ("offset_m:=[1, 2]", "Outer"),
    ],
)
def test_bad_values_name_the_field(override: str, field: str) -> None:
    with pytest.raises(ParameterError) as err:
        load_params(Outer, "sim_node", overrides=[override])
    assert err.value.name == field
    assert field in str(err.value)


def test_malformed_files(tmp_path: Path) -> None:
    with pytest.raises(ParameterError, match="not valid YAML"):
        load_params(Outer, "n", params_file=write(tmp_path, "a: [1, 2\n"))
    with pytest.raises(ParameterError, match="ros__parameters"):
        load_params(Outer, "n", params_file=write(tmp_path, "n:\n  dt_s: 1\n"))
    with pytest.raises(ParameterError, match="cannot read"):
        load_params(Outer, "n", params_file=tmp_path / "missing.yaml")


def test_parse_override_reads_yaml_values() -> None:
    assert parse_override("a:=1.5") == ("a", 1.5)
    assert parse_override("a:=[1, 2]") == ("a", [1, 2])
    assert parse_override("a:=true") == ("a", True)
    name, value = parse_override("a:=.inf")
    assert name == "a" and math.isinf(value)
    with pytest.raises(ParameterError):
        parse_override("novalue")


def test_describe_lists_nested_fields() -> None:
    names = [row[0] for row in describe(Outer)]
    assert "wind.sigma_mps" in names and "dt_s" in names


def test_parameter_error_survives_pickling_to_a_parent_process() -> None:
    """A worker's configuration error reaches the parent whole (a pool pickles exceptions; an
    error that cannot be rebuilt turns into a BrokenProcessPool that names nothing)."""
    import pickle

    err = ParameterError("np_steps", "must match the predictor's 20 steps")
    back = pickle.loads(pickle.dumps(err))
    assert isinstance(back, ParameterError)
    assert (back.name, back.problem, str(back)) == (err.name, err.problem, str(err))


def test_parameter_error_from_a_pool_worker_names_the_field() -> None:
    """End to end through a real process pool: the parent sees the ParameterError itself."""
    from concurrent.futures import ProcessPoolExecutor

    with ProcessPoolExecutor(max_workers=1) as pool:
        future = pool.submit(_raise_parameter_error, "drogue_wind_arx_file")
        with pytest.raises(ParameterError, match="drogue_wind_arx_file"):
            future.result(timeout=60)


def _raise_parameter_error(name: str) -> None:
    raise ParameterError(name, "raised in a worker")
