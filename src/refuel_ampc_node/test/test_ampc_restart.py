"""The AMPC restarts (observer, plan, closure profile) when the probe enters the handover range
after having been beyond the mode switch's hysteresis, as in a full mission where it computes
through the rendezvous; a run that starts at the handover point never restarts. NumPy receiver
model, the benchmark's oscillating drogue."""

from __future__ import annotations

import dataclasses

import numpy as np
from refuel_ampc_node.benchmarks import _drogue, closed_loop_setup
from refuel_ampc_node.controller import AmpcController
from refuel_ampc_node.params import AmpcParams
from refuel_core.records import ControllerStatus
from refuel_sim_node.numpy_plant import NumpyPlant

#: Ticks flown in each part of a test (0.4 s at 50 Hz: four MPC cycles).
TICKS = 20


def _setup() -> tuple[AmpcController, NumpyPlant, np.ndarray]:
    ctrl, plant, _, v_nom = closed_loop_setup(AmpcParams())
    return ctrl, plant, v_nom


def test_entry_into_the_handover_range_restarts_once_and_keeps_the_counters() -> None:
    ctrl, plant, v_nom = _setup()
    rec = plant.state
    far = rec.probe_tip_ned_m + np.array([30.0, 0.0, 0.0])
    ctrl.reset(rec, _drogue(0.0, far, v_nom))
    for _ in range(TICKS):
        rec = plant.step(ctrl.step(rec, _drogue(rec.t_s, far, v_nom)).command)
    assert ctrl.restarts == 0
    bad = dataclasses.replace(rec, euler_rad=np.array([np.nan, 0.0, 0.0]))
    assert ctrl.step(bad, _drogue(rec.t_s, far, v_nom)).status is ControllerStatus.INVALID_INPUT
    # The drogue is now 9 m ahead of the probe (it moves with the receiver's nominal velocity).
    near = far - np.array([21.0, 0.0, 0.0])
    for _ in range(TICKS):
        out = ctrl.step(rec, _drogue(rec.t_s, near, v_nom))
        assert out.status is ControllerStatus.OK and out.command.is_finite()
        rec = plant.step(out.command)
    assert ctrl.restarts == 1
    assert ctrl.rejected_inputs == 1


def test_a_run_started_at_the_handover_point_never_restarts() -> None:
    ctrl, plant, v_nom = _setup()
    rec = plant.state
    start = rec.probe_tip_ned_m + np.array([11.0, 0.0, 0.0])
    ctrl.reset(rec, _drogue(0.0, start, v_nom))
    for k in range(5 * TICKS):
        # The drogue comes 2 m closer over the run: from 11 m through the 10 m handover range.
        origin = start - np.array([2.0 * k / (5 * TICKS), 0.0, 0.0])
        rec = plant.step(ctrl.step(rec, _drogue(rec.t_s, origin, v_nom)).command)
    assert ctrl.restarts == 0
