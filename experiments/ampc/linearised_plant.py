"""The NumPy receiver with its dynamics frozen at their linearisation at trim (a diagnostic
plant: with ``-p relinearise:=false`` the MPC's model then *is* the plant)."""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt
from refuel_core.records import AircraftState
from refuel_sim_node.numpy_plant import NumpyPlant
from refuel_sim_node.rigid_body_model import StateIndex

FloatArray = npt.NDArray[np.float64]


class LinearisedPlant(NumpyPlant):
    """The NumPy receiver with its dynamics replaced by their linearisation at the trim it
    starts from: x_dot = f(x_t, u_t) + A (x - x_t) + B (u - u_t), with A's position columns
    zero (in calm air position does not act on the dynamics), integrated by the same RK4 and
    actuators as :class:`NumpyPlant`. A diagnostic plant."""

    def reset(self, initial: Any = None, t0_s: float = 0.0) -> AircraftState:
        """Trim as :class:`NumpyPlant` does, then freeze the linearisation there."""
        state = super().reset(initial, t0_s)
        x_t = self.x.copy()
        u_t = np.array([self.trim.elevator_rad, 0.0, 0.0, self.trim.throttle])
        lin = self.model.linearize(x_t, u_t, np.zeros(3))
        a = np.array(lin.a)
        a[:, [StateIndex.NORTH, StateIndex.EAST, StateIndex.DOWN]] = 0.0
        b = np.array(lin.b)
        f_t = np.array(lin.xdot)

        def step_rk4(x: FloatArray, u: FloatArray, dt_s: float, *_: object) -> FloatArray:
            def f(z: FloatArray) -> FloatArray:
                return np.asarray(f_t + a @ (z - x_t) + b @ (np.asarray(u) - u_t))

            k1 = f(x)
            k2 = f(x + 0.5 * dt_s * k1)
            k3 = f(x + 0.5 * dt_s * k2)
            k4 = f(x + dt_s * k3)
            return np.asarray(x + dt_s / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4))

        self.model.step_rk4 = step_rk4  # type: ignore[method-assign, assignment]
        return state
