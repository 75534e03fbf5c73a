"""/ampc/diagnostics on the wire: the message ampc_node publishes from the controller's last
cycle carries the cycle time, the planned closure and the wave-offs, and its CDR bytes decode
with rosbags (a second implementation) to the same values. The wave-off is made to happen: the
drogue starts 1.5 m ahead of the probe and 0.6 m to the side (inside the wave-off's 2 m range,
outside its 0.4 m radius)."""

from __future__ import annotations

import numpy as np
import refuel_msgs_py as rm
from refuel_ampc_node.benchmarks import _drogue, closed_loop_setup
from refuel_ampc_node.node import diagnostics_msg
from refuel_ampc_node.params import load_ampc_params
from refuel_msgs_py import convert

#: Drogue start relative to the probe tip: ahead [m] and to the side (east, NED) [m].
AHEAD_M = 1.5
SIDE_M = 0.6
#: Lockstep ticks flown (several MPC cycles of 0.1 s at 50 Hz ticks).
TICKS = 30


def test_diagnostics_message_reports_the_wave_off_and_decodes_with_rosbags() -> None:
    params = load_ampc_params()
    assert params.wave_off_range_m > AHEAD_M and params.wave_off_radius_m < SIDE_M
    ctrl, plant, origin, v_nom = closed_loop_setup(params, ahead_m=AHEAD_M)
    origin = origin + np.array([0.0, SIDE_M, 0.0])
    receiver = plant.state
    drogue = _drogue(0.0, origin, v_nom)
    ctrl.reset(receiver, drogue)
    output = None
    for _ in range(TICKS):
        output = ctrl.step(receiver, drogue)
        receiver = plant.step(output.command)
        drogue = _drogue(receiver.t_s, origin, v_nom)
    d = ctrl.last_diagnostics
    assert d is not None and output is not None
    assert d.wave_offs == 1 and d.closure_ref_mps < 0.0
    assert 0.0 < d.cycle_time_ms < 1e3

    msg = diagnostics_msg(TICKS, d.t_s, output, d)
    back = rm.typestore().deserialize_cdr(rm.serialize(msg), "refuel_msgs/msg/SolverStatus")
    assert back.wave_offs == 1
    assert back.closure_ref_mps == d.closure_ref_mps
    assert back.cycle_time_ms == d.cycle_time_ms
    assert back.solve_time_ms == d.solve_time_ms and back.iterations == d.iterations
    np.testing.assert_array_equal(np.asarray(back.d_hat), d.d_hat)
    assert back.status == convert.STATUS_CODES[output.status]
    assert back.step == TICKS
