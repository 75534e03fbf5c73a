"""Far from trim the AMPC's linearisations overflow (a full mission where the rendezvous strayed
200 m off the drogue, banked and heading away: paper scenario ``full`` with modest sensing, seed
1): the overflow comes back as a value (a fallback status, finite commands), and the console is
not flooded with numpy's floating-point warnings."""

from __future__ import annotations

import warnings

import numpy as np
from refuel_ampc_node.controller import AmpcController
from refuel_ampc_node.params import load_ampc_params
from refuel_core.records import AircraftState, ControllerStatus, DrogueState

DT_S = 0.02
#: The receiver of that mission at t = 44.9 s [m, m/s, rad], NED, and the drogue.
RECEIVER_CG_NED_M = np.array([5240.9, 200.0, -5942.5])
RECEIVER_VEL_NED_MPS = np.array([65.0, -85.2, -7.7])
RECEIVER_EULER_RAD = np.array([-0.33, 0.18, -1.03])
DROGUE_NED_M = np.array([5340.9, -2.07, -5988.5])
DROGUE_VEL_NED_MPS = np.array([119.8, 0.15, -0.14])


def _receiver(t: float) -> AircraftState:
    cg = RECEIVER_CG_NED_M + RECEIVER_VEL_NED_MPS * t
    z = np.zeros(3)
    return AircraftState(t, cg, RECEIVER_VEL_NED_MPS, np.array([107.0, 0.0, 5.0]),
                         RECEIVER_EULER_RAD, z, 107.4, 0.05, 0.0, z, 0.5, z,
                         cg + np.array([2.0, -2.0, 0.0]))


def _drogue(t: float) -> DrogueState:
    return DrogueState(t, DROGUE_NED_M + DROGUE_VEL_NED_MPS * t, DROGUE_VEL_NED_MPS, 5000.0,
                       np.zeros((0, 3)))


def test_overflowing_linearisations_are_values_not_warnings() -> None:
    controller = AmpcController(load_ampc_params())
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        outputs = [controller.step(_receiver(k * DT_S), _drogue(k * DT_S)) for k in range(500)]
    assert [str(w.message) for w in caught if issubclass(w.category, RuntimeWarning)] == []
    assert all(o.command.is_finite() for o in outputs)
    statuses = {o.status for o in outputs}
    assert ControllerStatus.FALLBACK_SHIFTED_PLAN in statuses or \
        ControllerStatus.FALLBACK_LQR in statuses
