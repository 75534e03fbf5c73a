"""Determinism of the AMPC: the QP's limit is its iteration cap, so a machine that runs slow
(here a wall clock that jumps forward 60 ms at every reading, so every solve looks 60 ms long,
beyond the old 50 ms solve limit, and every cycle 120 ms, beyond the 0.1 s period) gives exactly
the same commands; the slowness is only reported (``deadline_misses``). NumPy receiver model, a
drogue oscillating at the paper's scale."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from refuel_ampc_node.benchmarks import _drogue, closed_loop_setup
from refuel_ampc_node.controller import AmpcController
from refuel_ampc_node.params import AmpcParams

from refuel_ampc_node import controller as controller_module
from refuel_ampc_node import solvers as solvers_module

#: 40 MPC cycles (4 s) of the closed loop: long enough for the solver to work on every cycle.
TICKS = 200
#: How far the fake wall clock jumps per reading [s].
CLOCK_JUMP_S = 0.06


def _fly(params: AmpcParams) -> tuple[np.ndarray, AmpcController]:
    ctrl, plant, origin, v_nom = closed_loop_setup(params)
    rec = plant.state
    drogue = _drogue(0.0, origin, v_nom)
    ctrl.reset(rec, drogue)
    cmds = []
    for _ in range(TICKS):
        out = ctrl.step(rec, drogue)
        cmds.append(out.command.as_array())
        rec = plant.step(out.command)
        drogue = _drogue(rec.t_s, origin, v_nom)
    return np.array(cmds), ctrl


class _JumpingClock:
    def __init__(self) -> None:
        self._ticks = itertools.count()

    def perf_counter(self) -> float:
        return next(self._ticks) * CLOCK_JUMP_S

    def thread_time(self) -> float:
        return self.perf_counter()


def test_a_slow_machine_gives_the_same_commands(monkeypatch: pytest.MonkeyPatch) -> None:
    params = AmpcParams()
    quiet, _ = _fly(params)
    monkeypatch.setattr(solvers_module, "time", _JumpingClock())
    monkeypatch.setattr(controller_module, "time", _JumpingClock())
    slow, ctrl = _fly(params)
    np.testing.assert_array_equal(slow, quiet)
    assert ctrl.optimiser.fallbacks == 0
    # Every cycle looked slower than the period: reported, not acted on.
    assert ctrl.deadline_misses == len(ctrl.cycle_times_ms) > 0


def test_a_tight_wall_clock_limit_would_change_them(monkeypatch: pytest.MonkeyPatch) -> None:
    """The counter-check: with the old style of limit (50 ms, below the fake clock's jump) the
    same slow clock turns solves into failures and the commands differ."""
    quiet, _ = _fly(AmpcParams(solver_time_limit_s=0.05))
    monkeypatch.setattr(solvers_module, "time", _JumpingClock())
    slow, ctrl = _fly(AmpcParams(solver_time_limit_s=0.05))
    assert ctrl.optimiser.fallbacks > 0
    assert not np.array_equal(slow, quiet)
