"""YAML reading of parameters and scenarios: YAML 1.2 numbers, booleans, strings, file errors.

Every YAML read in refuel_core goes through :class:`refuel_core.params.YamlLoader`; these tests
pin what it reads (the YAML 1.2 core number forms, the booleans PyYAML always read, strings left
alone), that non-finite numbers are refused naming the field, and that an empty, undecodable or
malformed file, or a scenario file without its section, is an error naming the file.
"""

from __future__ import annotations

import math
import random
import re
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest
import yaml
from refuel_core.params import (
    ParameterError,
    YamlFileError,
    dump_yaml,
    load_params,
    load_yaml,
    param,
    parse_override,
    read_params_file,
    read_yaml_file,
)
from refuel_core.scenario import SCENARIO_SECTION, load_scenario_file
from refuel_core.scenarios import embedded_scenario_path, embedded_scenarios, load_scenario

#: Seed of the generated examples of the property tests: the same cases on every run and machine
#: (seeded ``random`` rather than hypothesis, which refuel_core's package.xml does not declare).
PROPERTY_SEED = 20240917
#: Generated examples per property test.
PROPERTY_EXAMPLES = 500
#: Characters of the generated strings: what numbers, booleans and YAML syntax are made of.
STRING_ALPHABET = "0123456789.+-_eExXoObB:~ yesnoONtrufalsinfINFNaN#'\"[]{},&*!|>%@`\tàé名"
#: Random bytes that are not UTF-8 (0xff never occurs in UTF-8), NULs and control bytes included.
BINARY_BYTES = bytes([0xFF, 0xFE, 0x00, 0x01, 0x9C, 0x80, 0xC3, 0x28]) * 16
#: Repository root (this file is src/refuel_core/test/test_params_yaml.py).
REPO_ROOT = Path(__file__).resolve().parents[3]
#: Folders of the shipped YAML files (node configs, scenarios, experiment tunings).
SHIPPED_YAML_DIRS = ("src", "experiments")


@dataclass(frozen=True)
class Knobs:
    """A small parameter set with one field of each kind the loader must feed."""

    period_s: float = param(0.02, "control period [s]", low=1e-3, high=2000.0)
    count: int = param(3, "a count")
    enabled: bool = param(False, "a switch")
    label: str = param("x", "a name")
    gains: tuple[float, ...] = param([1.0, 2.0], "gains")
    ceiling_m: float = param(math.inf, "a limit that may be infinite", allow_non_finite=True)


def _write(tmp_path: Path, text: str | bytes, name: str = "p.yaml") -> Path:
    path = tmp_path / name
    if isinstance(text, bytes):
        path.write_bytes(text)
    else:
        path.write_text(text, encoding="utf-8")
    return path


# ----------------------------------------------------------------------------------- numbers


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("1e3", 1000.0),
        ("2e-2", 0.02),
        ("1E3", 1000.0),
        ("+1.5", 1.5),
        ("-1.5", -1.5),
        (".5", 0.5),
        ("-.5", -0.5),
        ("1.", 1.0),
        ("1.5e+3", 1500.0),
        ("6.02e23", 6.02e23),
        ("1_000.5", 1000.5),
        ("-.inf", -math.inf),
        ("+.inf", math.inf),
        (".Inf", math.inf),
        (".INF", math.inf),
    ],
)
def test_yaml_1_2_floats(text: str, expected: float) -> None:
    value = load_yaml(text)
    assert isinstance(value, float) and value == expected


@pytest.mark.parametrize("text", [".nan", ".NaN", ".NAN"])
def test_nan_forms(text: str) -> None:
    value = load_yaml(text)
    assert isinstance(value, float) and math.isnan(value)


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("0", 0),
        ("42", 42),
        ("-42", -42),
        ("+42", 42),
        ("1_000", 1000),
        ("0x1F", 31),
        ("0o17", 15),
        ("0b101", 5),
        # YAML 1.2: a leading zero is decimal (YAML 1.1 read it as octal); 0o17 is the octal form.
        ("017", 17),
    ],
)
def test_yaml_1_2_integers(text: str, expected: int) -> None:
    value = load_yaml(text)
    assert type(value) is int and value == expected


@pytest.mark.parametrize(
    "text",
    ["1e", "e3", "1_", "_1", "0x", "0xG", "1.2.3", "1e3.5", "--1", "inf", "nan", "1:30", "."],
)
def test_near_numbers_stay_strings(text: str) -> None:
    assert load_yaml(text) == text


def _digits(rng: random.Random) -> str:
    return "".join(rng.choice("0123456789") for _ in range(rng.randint(1, 6)))


def _core_float_text(rng: random.Random) -> str:
    """A random text of the YAML 1.2 core float pattern (which plain integers match too)."""
    sign = rng.choice(("", "-", "+"))
    form = rng.randrange(3)
    if form == 0:
        mantissa = "." + _digits(rng)
    elif form == 1:
        mantissa = _digits(rng)
    else:
        mantissa = _digits(rng) + "." + rng.choice(("", _digits(rng)))
    exponent = ""
    if rng.random() < 0.5:
        exponent = rng.choice("eE") + rng.choice(("", "-", "+")) + str(rng.randint(0, 400))
    return sign + mantissa + exponent


def test_every_yaml_1_2_core_float_reads_as_python_reads_it() -> None:
    """The core schema's float pattern, drawn at random: the value is Python's float of the text
    (an int where the text is a plain integer, which the core schema resolves first)."""
    rng = random.Random(PROPERTY_SEED)
    for _ in range(PROPERTY_EXAMPLES):
        text = _core_float_text(rng)
        value = load_yaml(text)
        if re.fullmatch(r"[-+]?[0-9]+", text):
            assert type(value) is int and value == int(text, 10), text
        else:
            assert isinstance(value, float) and value == float(text), text


def test_integers_read_back_in_every_base() -> None:
    rng = random.Random(PROPERTY_SEED)
    numbers = [0, 1, -1, 2**63, -(2**63)]
    numbers += [rng.randint(-(10**30), 10**30) for _ in range(PROPERTY_EXAMPLES)]
    for number in numbers:
        sign = "-" if number < 0 else ""
        for text in (str(number), f"{sign}{abs(number):#x}", f"{sign}{abs(number):#o}"):
            value = load_yaml(text)
            assert type(value) is int and value == number, text


def test_python_float_text_reads_back() -> None:
    """``repr`` of any float (``1e-07``, ``5e-324``; ``inf`` spelled ``.inf``) reads back."""
    rng = random.Random(PROPERTY_SEED)
    numbers = [0.0, -0.0, 5e-324, 1.7976931348623157e308, math.inf, -math.inf]
    numbers += [
        math.ldexp(rng.uniform(-1.0, 1.0), rng.randint(-1074, 1024))
        for _ in range(PROPERTY_EXAMPLES)
    ]
    for number in numbers:
        text = repr(number) if math.isfinite(number) else ("-" if number < 0 else "") + ".inf"
        value = load_yaml(text)
        assert value == number and math.copysign(1.0, value) == math.copysign(1.0, number), text


def test_dump_then_load_is_the_identity_for_strings() -> None:
    """Whatever a string looks like (``1e3``, ``.5``, ``yes``), the dumper quotes it as needed."""
    rng = random.Random(PROPERTY_SEED)
    texts = ["", "1e3", ".5", "+1.5", "0x1F", "0o17", "1_000", ".nan", "-.inf", "yes", "null"]
    texts += [
        "".join(rng.choice(STRING_ALPHABET) for _ in range(rng.randint(1, 12)))
        for _ in range(PROPERTY_EXAMPLES)
    ]
    for text in texts:
        assert load_yaml(dump_yaml({"value": text})) == {"value": text}, text


def test_dumped_numbers_read_back() -> None:
    values = {"a": 1e20, "b": -0.0, "c": 31, "d": math.inf, "e": [1.5, 2]}
    assert load_yaml(dump_yaml(values)) == values


# ------------------------------------------------------------------------ booleans and strings


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("true", True),
        ("True", True),
        ("TRUE", True),
        ("false", False),
        ("False", False),
        ("FALSE", False),
        # YAML 1.1 words, kept: PyYAML always read them so, and ROS 2's parser does too.
        ("yes", True),
        ("Yes", True),
        ("no", False),
        ("NO", False),
        ("on", True),
        ("off", False),
    ],
)
def test_booleans(text: str, expected: bool) -> None:
    assert load_yaml(text) is expected


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("'1e3'", "1e3"),
        ('"0x1F"', "0x1F"),
        ("'yes'", "yes"),
        ("y", "y"),
        ("n", "n"),
        ("ampc", "ampc"),
        ("2024-01-01", "2024-01-01"),
        ("12:30:00", "12:30:00"),
        ("=", "="),
        ("~", None),
        ("null", None),
    ],
)
def test_strings_and_null(text: str, expected: Any) -> None:
    assert load_yaml(text) == expected


def _leaves(doc: Any, where: str = "") -> Iterator[tuple[str, Any]]:
    if isinstance(doc, dict):
        for key, value in doc.items():
            yield from _leaves(value, f"{where}.{key}")
    elif isinstance(doc, list):
        for i, value in enumerate(doc):
            yield from _leaves(value, f"{where}[{i}]")
    else:
        yield where, doc


def _shipped_yaml_files() -> list[Path]:
    files: list[Path] = []
    for folder in SHIPPED_YAML_DIRS:
        files.extend(p for p in (REPO_ROOT / folder).rglob("*.yaml") if ".venv" not in p.parts)
    return sorted(files)


def test_shipped_yaml_files_read_as_before() -> None:
    """Backward compatibility: every shipped YAML reads as PyYAML's YAML 1.1 loader read it,
    except for text that 1.1 left a string and 1.2 reads as a number (``1e3``)."""
    files = _shipped_yaml_files()
    assert files, "no shipped YAML found"
    for path in files:
        old = dict(_leaves(yaml.safe_load(path.read_text(encoding="utf-8"))))
        new = dict(_leaves(read_yaml_file(path)))
        assert old.keys() == new.keys(), path
        for where, value in new.items():
            before = old[where]
            if isinstance(before, str) and isinstance(value, int | float):
                continue
            assert type(value) is type(before) and value == before, (path, where)


# ------------------------------------------------------------------- numbers in parameters


@pytest.mark.parametrize(
    ("override", "field", "expected"),
    [
        ("period_s:=1e3", "period_s", 1000.0),
        ("period_s:=2e-2", "period_s", 0.02),
        ("period_s:=+1.5", "period_s", 1.5),
        ("period_s:=.5", "period_s", 0.5),
        ("period_s:=1_000", "period_s", 1000.0),
        ("count:=0x1F", "count", 31),
        ("count:=0o17", "count", 15),
        ("count:=1_000", "count", 1000),
        ("enabled:=yes", "enabled", True),
        ("label:='1e3'", "label", "1e3"),
        ("gains:=[1e3, .5, -2e-2]", "gains", (1000.0, 0.5, -0.02)),
        ("ceiling_m:=.inf", "ceiling_m", math.inf),
    ],
)
def test_overrides_take_every_number_form(override: str, field: str, expected: Any) -> None:
    params = load_params(Knobs, "knobs", overrides=[override])
    assert getattr(params, field) == expected


def test_files_take_every_number_form(tmp_path: Path) -> None:
    path = _write(
        tmp_path,
        "knobs:\n  ros__parameters:\n"
        "    period_s: 2e-2\n    count: 0x10\n    gains: [1e3, +.5]\n    ceiling_m: -.inf\n",
    )
    params = load_params(Knobs, "knobs", params_file=path)
    assert params.period_s == 0.02 and params.count == 16
    assert params.gains == (1000.0, 0.5) and params.ceiling_m == -math.inf


@pytest.mark.parametrize(
    ("override", "field"),
    [
        ("period_s:=.nan", "period_s"),
        ("period_s:=.inf", "period_s"),
        ("period_s:=-.inf", "period_s"),
        ("gains:=[1.0, .nan]", "gains[1]"),
    ],
)
def test_non_finite_is_refused_naming_the_field(override: str, field: str) -> None:
    with pytest.raises(ParameterError, match="finite") as err:
        load_params(Knobs, "knobs", overrides=[override])
    assert err.value.name == field and f"'{field}'" in str(err.value)


def test_field_that_allows_non_finite_takes_nan() -> None:
    params = load_params(Knobs, "knobs", overrides=["ceiling_m:=.nan"])
    assert math.isnan(params.ceiling_m)


def test_a_number_is_not_a_string() -> None:
    """As in ROS 2, ``-p label:=1e3`` is a double; a string parameter wants it quoted."""
    with pytest.raises(ParameterError, match="expected a string") as err:
        load_params(Knobs, "knobs", overrides=["label:=1e3"])
    assert err.value.name == "label"


def test_override_syntax_error_gives_line_and_column() -> None:
    with pytest.raises(ParameterError, match=r"line 1, column \d+") as err:
        parse_override("gains:=[1, 2")
    assert err.value.name == "gains" and "\n" not in str(err.value)


# ------------------------------------------------------------------------------ file errors


def test_undecodable_file_names_the_file(tmp_path: Path) -> None:
    path = _write(tmp_path, BINARY_BYTES, "random.yaml")
    with pytest.raises(YamlFileError, match="not UTF-8") as err:
        read_yaml_file(path)
    assert str(path) in str(err.value) and err.value.path == str(path)
    with pytest.raises(ParameterError, match="not UTF-8") as perr:
        load_params(Knobs, "knobs", params_file=path)
    assert str(path) in str(perr.value)


def test_any_bytes_give_values_or_a_parameter_error(tmp_path: Path) -> None:
    """Whatever a file holds, reading it gives values or a ParameterError naming it, nothing
    else (random bytes, and random YAML-ish text)."""
    rng = random.Random(PROPERTY_SEED)
    path = tmp_path / "any.yaml"
    for i in range(PROPERTY_EXAMPLES):
        if i % 2:
            path.write_bytes(rng.randbytes(rng.randint(1, 256)))
        else:
            path.write_text(
                "".join(rng.choice(STRING_ALPHABET + "\n") for _ in range(rng.randint(1, 64))),
                encoding="utf-8",
            )
        try:
            values = read_params_file(path, "knobs")
        except ParameterError as exc:
            assert str(path) in str(exc) and "\n" not in str(exc)
        else:
            assert isinstance(values, dict)


def test_control_characters_are_refused_naming_the_file(tmp_path: Path) -> None:
    path = _write(tmp_path, "knobs:\n  ros__parameters: {count: 1\x00}\n")
    with pytest.raises(ParameterError, match="not valid YAML") as err:
        load_params(Knobs, "knobs", params_file=path)
    assert str(path) in str(err.value)


def test_syntax_error_names_file_line_and_column(tmp_path: Path) -> None:
    path = _write(tmp_path, "knobs:\n  ros__parameters:\n    gains: [1, 2\n")
    with pytest.raises(ParameterError, match=r"not valid YAML: line \d+, column \d+") as err:
        load_params(Knobs, "knobs", params_file=path)
    assert str(path) in str(err.value) and "\n" not in str(err.value)


def test_unreadable_file_names_the_file(tmp_path: Path) -> None:
    with pytest.raises(ParameterError, match="cannot read") as err:
        load_params(Knobs, "knobs", params_file=tmp_path)
    assert str(tmp_path) in str(err.value)


def test_yaml_file_error_survives_pickling() -> None:
    import pickle

    err = YamlFileError("a.yaml", "a.yaml is not valid YAML")
    back = pickle.loads(pickle.dumps(err))
    assert (back.path, back.problem, str(back)) == (err.path, err.problem, str(err))


# ------------------------------------------------------------------------------ file layout


def test_node_file_without_the_nodes_section_gives_nothing(tmp_path: Path) -> None:
    """ROS 2 semantics: one params file may hold other nodes' sections only."""
    path = _write(tmp_path, "other_node:\n  ros__parameters: {count: 9}\n")
    assert read_params_file(path, "knobs") == {}
    assert load_params(Knobs, "knobs", params_file=path) == Knobs()
    assert read_params_file(_write(tmp_path, "", "empty.yaml"), "knobs") == {}


def test_wildcard_section_applies_to_every_node(tmp_path: Path) -> None:
    path = _write(tmp_path, "/**:\n  ros__parameters: {count: 7}\n")
    assert load_params(Knobs, "knobs", params_file=path).count == 7


@pytest.mark.parametrize(
    ("text", "problem"),
    [
        ("- 1\n- 2\n", "top level must map node names, got a list"),
        ("just text\n", "top level must map node names, got a string"),
        ("knobs:\n", "'knobs' must contain a 'ros__parameters' map"),
        ("knobs:\n  count: 1\n", "'knobs' must contain a 'ros__parameters' map"),
        ("knobs:\n  ros__parameters: [1]\n", "'knobs.ros__parameters' is not a map"),
    ],
)
def test_wrong_layout_names_the_file(tmp_path: Path, text: str, problem: str) -> None:
    path = _write(tmp_path, text)
    with pytest.raises(ParameterError) as err:
        read_params_file(path, "knobs")
    assert str(path) in str(err.value) and problem in str(err.value)


@pytest.mark.parametrize(
    ("text", "problem"),
    [
        ("", "is empty"),
        ("# only a comment\n", "is empty"),
        ("other_node:\n  ros__parameters: {a: 1}\n", "has no 'scenario' section"),
        ("/**:\n  ros__parameters: {seed: 1}\n", "has no 'scenario' section"),
        ("scenario:\n", "'scenario' must contain a 'ros__parameters' map"),
        ("scenario:\n  name: x\n", "'scenario' must contain a 'ros__parameters' map"),
        ("[1, 2]\n", "top level must map node names"),
    ],
)
def test_scenario_file_needs_its_section(tmp_path: Path, text: str, problem: str) -> None:
    path = _write(tmp_path, text, "my_scenario.yaml")
    with pytest.raises(ParameterError) as err:
        load_scenario_file(path)
    assert str(path) in str(err.value) and problem in str(err.value)
    with pytest.raises(ParameterError, match=re.escape(str(path))):
        load_scenario(str(path))


def test_scenario_file_with_its_section_loads(tmp_path: Path) -> None:
    path = _write(
        tmp_path,
        f"{SCENARIO_SECTION}:\n  ros__parameters:\n    name: mine\n    time_limit_s: 1e2\n"
        "    control_period_s: 2e-2\n",
        "mine.yaml",
    )
    scenario = load_scenario_file(path, ("seed:=0x2",))
    assert (scenario.name, scenario.time_limit_s, scenario.seed) == ("mine", 100.0, 2)
    assert scenario.control_period_s == 0.02


def test_embedded_scenarios_load() -> None:
    for name in embedded_scenarios():
        assert load_scenario(name).name == name, embedded_scenario_path(name)


def test_scenario_overrides_take_yaml_1_2_numbers() -> None:
    scenario = load_scenario("default", ("time_limit_s:=1e3", "control_period_s:=2e-2"))
    assert scenario.time_limit_s == 1000.0 and scenario.control_period_s == 0.02
    with pytest.raises(ParameterError, match="finite") as err:
        load_scenario("default", ("time_limit_s:=.nan",))
    assert err.value.name == "time_limit_s"
