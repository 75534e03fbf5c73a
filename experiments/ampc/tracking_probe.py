"""How well the AMPC tracks a known swinging target, and why it loses it:
``python -m experiments.ampc.tracking_probe --lateral-m 1.5 --vertical-m 1.0 --plant numpy``.

A controlled experiment, never the shipped loop: calm air, a target that swings sinusoidally
at the paper-scenario drogue's frequencies (lateral 0.22 Hz, vertical 0.31 Hz; README) while
moving at the receiver's trim ground velocity 10 m ahead of the probe, a *clairvoyant*
predictor (the controller is told the target's exact future: no predictor error), and the
closure held back (the closure gate never opens), so the run measures tracking alone. The
plant is one of

* ``jsbsim`` - the JSBSim receiver;
* ``numpy`` - the NumPy 6-DOF model the MPC linearises (RK4: the model is exact);
* ``linear`` - that model's linearisation at trim, integrated by RK4 (with
  ``-p relinearise:=false`` the MPC's model then *is* the plant).

Comparing ``linear`` with ``numpy`` separates what the MPC design can do from what the plant's
nonlinearity takes away. Prints the tracking RMS per axis after the first ``SCORE_FROM_S``
seconds, the largest bank and sideslip and whether the run diverged.
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Sequence

import numpy as np
import numpy.typing as npt
from refuel_ampc_node.params import AmpcParams, load_ampc_params
from refuel_core.frames import ned_to_tanker
from refuel_core.records import ActuatorCommand, DrogueState
from refuel_sim_node.jsbsim_plant import JSBSimPlant, PlantParams
from refuel_sim_node.numpy_plant import NumpyPlant

from experiments.ampc.clairvoyant import ClairvoyantPredictor, DiagnosticController
from experiments.ampc.drogue_record import DrogueRecord
from experiments.ampc.linearised_plant import LinearisedPlant

FloatArray = npt.NDArray[np.float64]

#: The paper-scenario drogue's dominant frequencies, lateral and vertical [Hz] (README).
LATERAL_HZ = 0.22
VERTICAL_HZ = 0.31
#: Target start ahead of the probe tip [m] (the handover range).
START_AHEAD_M = 10.0
#: Tracking is scored from this time [s] (after the start transient) to the end of the run.
SCORE_FROM_S = 10.0
#: A run whose lateral or vertical error passes this [m] has diverged (far beyond the mode
#: switch's 2 m breakaway limit; the loop does not come back from there).
DIVERGED_M = 10.0
#: Plants of the experiment.
PLANTS = ("jsbsim", "numpy", "linear")


def _plant(kind: str) -> JSBSimPlant | NumpyPlant:
    params = PlantParams(control_period_s=0.02)
    if kind == "jsbsim":
        return JSBSimPlant(params=params)
    if kind == "linear":
        return LinearisedPlant(params=params)
    return NumpyPlant(params=params)


def probe(params: AmpcParams, plant_kind: str, lateral_m: float, vertical_m: float,
          duration_s: float) -> dict[str, float]:
    """One run; RMS tracking error X/Y/Z [m] after SCORE_FROM_S, max |bank|, max |sideslip|
    [deg], diverged (0/1)."""
    with _plant(plant_kind) as plant:
        state = plant.state
        controller = DiagnosticController(params, None)
        v_nom = controller.model.operating_point.v_nom_ned_mps
        start = state.probe_tip_ned_m + np.array([START_AHEAD_M, 0.0, 0.0])
        w_y, w_z = 2.0 * math.pi * LATERAL_HZ, 2.0 * math.pi * VERTICAL_HZ

        def target(t: float) -> tuple[FloatArray, FloatArray]:
            # NED: east is the tanker frame's -Y at track 0, down its -Z.
            off = np.array([0.0, lateral_m * math.sin(w_y * t), vertical_m * math.sin(w_z * t)])
            rate = np.array([0.0, lateral_m * w_y * math.cos(w_y * t),
                             vertical_m * w_z * math.cos(w_z * t)])
            return start + v_nom * t + off, v_nom + rate

        times = np.arange(0.0, duration_s + 5.0, params.dt_s / 5.0)
        pv = [target(float(t)) for t in times]
        record = DrogueRecord(times, np.array([p for p, _ in pv]), np.array([v for _, v in pv]))
        controller.predictor = ClairvoyantPredictor(record, controller)  # type: ignore[assignment]
        p0, v0 = target(state.t_s)
        controller.reset(state, DrogueState(state.t_s, p0, v0))
        errors, banks, betas = [], [], []
        diverged = False
        while state.t_s < duration_s:
            p, v = target(state.t_s)
            out = controller.step(state, DrogueState(state.t_s, p, v))
            state = plant.step(ActuatorCommand.from_array(out.command.as_array()))
            p, _ = target(state.t_s)
            err = ned_to_tanker(state.probe_tip_ned_m - p, 0.0)
            if max(abs(err[1]), abs(err[2])) > DIVERGED_M or not np.all(np.isfinite(err)):
                diverged = True
                break
            if state.t_s >= SCORE_FROM_S:
                errors.append(err)
                banks.append(abs(state.euler_rad[0]))
                betas.append(abs(state.beta_rad))
    e = np.array(errors) if errors else np.full((1, 3), np.nan)
    e[:, 0] -= np.mean(e[:, 0])  # X is held behind the target by the gate: score its wander
    rms = np.sqrt(np.mean(e**2, axis=0))
    return {"rms_x_m": float(rms[0]), "rms_y_m": float(rms[1]), "rms_z_m": float(rms[2]),
            "max_bank_deg": math.degrees(max(banks)) if banks else math.nan,
            "max_sideslip_deg": math.degrees(max(betas)) if betas else math.nan,
            "diverged": float(diverged)}


def main(argv: Sequence[str] | None = None) -> int:
    """CLI: one probe run, printed as name = value lines."""
    ap = argparse.ArgumentParser(prog="python -m experiments.ampc.tracking_probe",
                                 description=__doc__.split("\n\n")[0])
    ap.add_argument("--lateral-m", type=float, default=1.0, help="lateral amplitude [m]")
    ap.add_argument("--vertical-m", type=float, default=0.0, help="vertical amplitude [m]")
    ap.add_argument("--plant", choices=PLANTS, default="numpy")
    ap.add_argument("--duration-s", type=float, default=35.0)
    ap.add_argument("-p", "--param", action="append", default=[], metavar="NAME:=VALUE",
                    help="AMPC parameter override (repeatable)")
    args = ap.parse_args(argv)
    # The closure gate never opens: tracking behind the target, not docking.
    params = load_ampc_params(overrides=("closure_gate_radius_m:=0.01",
                                         "closure_gate_window_m:=[6.0, 5.0]", *args.param))
    result = probe(params, args.plant, args.lateral_m, args.vertical_m, args.duration_s)
    print(f"plant {args.plant}, lateral {args.lateral_m} m at {LATERAL_HZ} Hz, vertical "
          f"{args.vertical_m} m at {VERTICAL_HZ} Hz, {' '.join(args.param) or 'shipped'}")
    for key, value in result.items():
        print(f"  {key} = {value:.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
