"""Fuzzy PID: the precomputed surfaces against scikit-fuzzy's own inference, the rule base's
symmetry, the scheduler's ranges and the parameter checks."""

from __future__ import annotations

import numpy as np
import pytest
from refuel_baseline_node.fuzzy_pid import (
    OUTPUTS,
    RULES,
    TERMS,
    FuzzyGainScheduler,
    FuzzyParams,
    build_control_system,
    fuzzy_surface,
    skfuzzy_outputs,
)
from refuel_baseline_node.reference import TrackingError
from refuel_core.params import ParameterError, build

#: Largest bilinear-interpolation error of the 41 x 41 table between its nodes, on the [-1, 1]
#: output universe (measured 0.043 at 200 random points; the stated tolerance).
INTERPOLATION_TOLERANCE = 0.05


def test_table_equals_skfuzzy_at_the_grid_nodes() -> None:
    params = FuzzyParams()
    surface = fuzzy_surface(params)
    system = build_control_system(params.universe_points)
    rng = np.random.default_rng(11)
    i = rng.integers(0, surface.grid.size, 40)
    j = rng.integers(0, surface.grid.size, 40)
    reference = skfuzzy_outputs(system, surface.grid[i], surface.grid[j])
    table = np.array([surface(float(surface.grid[a]), float(surface.grid[b]))
                      for a, b in zip(i, j, strict=True)])
    np.testing.assert_allclose(table, reference, atol=1e-12)


def test_table_interpolates_skfuzzy_between_nodes() -> None:
    params = FuzzyParams()
    surface = fuzzy_surface(params)
    system = build_control_system(params.universe_points)
    pts = np.random.default_rng(5).uniform(-1.0, 1.0, (60, 2))
    reference = skfuzzy_outputs(system, pts[:, 0], pts[:, 1])
    table = np.array([surface(float(a), float(b)) for a, b in pts])
    assert np.max(np.abs(table - reference)) < INTERPOLATION_TOLERANCE


def test_rule_base_is_odd_symmetric_and_complete() -> None:
    n = len(TERMS)
    for name in OUTPUTS:
        rows = RULES[name]
        assert len(rows) == n and all(len(r) == n for r in rows)
        for i in range(n):
            for j in range(n):
                assert rows[i][j] == rows[n - 1 - i][n - 1 - j], (name, i, j)
    # The inference inherits the symmetry: outputs at (E, EC) equal those at (-E, -EC).
    surface = fuzzy_surface(FuzzyParams())
    for e, ec in [(0.4, -0.7), (0.9, 0.2), (-0.3, 0.5)]:
        np.testing.assert_allclose(surface(e, ec), surface(-e, -ec), atol=1e-9)


def test_heuristics_show_in_the_surfaces() -> None:
    surface = fuzzy_surface(FuzzyParams())
    growing_large = surface(1.0, 1.0)
    settled = surface(0.0, 0.0)
    # Large and growing error: more kp, less ki, less kd than near the set point.
    assert growing_large[0] > 0.5 and growing_large[1] < -0.5 and growing_large[2] < -0.5
    # At the set point with no rate: kp nominal, ki raised.
    assert abs(settled[0]) < 1e-9 and settled[1] > 0.5


def _err(e: np.ndarray, de: np.ndarray) -> TrackingError:
    return TrackingError(0.0, e, de, e, de, 0.0, 0.0)


def test_scheduler_scales_lie_within_the_spans() -> None:
    params = FuzzyParams()
    sched = FuzzyGainScheduler(params)
    rng = np.random.default_rng(2)
    for _ in range(200):
        scales = sched.scales(_err(rng.normal(0, 3, 3), rng.normal(0, 3, 3)))
        assert scales.shape == (3, 3)
        assert np.all(scales >= 1.0 - params.spans - 1e-12)
        assert np.all(scales <= 1.0 + params.spans + 1e-12)
    # Saturated inputs give the corner of the surface.
    far = sched.scales(_err(np.full(3, 50.0), np.full(3, 50.0)))
    corner = 1.0 + params.spans * sched.surface(1.0, 1.0)
    np.testing.assert_allclose(far, np.tile(corner, (3, 1)))


def test_fuzzy_params_are_validated() -> None:
    with pytest.raises(ParameterError, match="error_scale_m"):
        build(FuzzyParams, {"error_scale_m": [1.0, 1.0]})
    with pytest.raises(ParameterError, match="span_ki"):
        build(FuzzyParams, {"span_ki": 1.5})
