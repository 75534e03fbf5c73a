"""``refuel bench`` metrics of the AMPC (see :mod:`refuel_bringup.bench`).

* ``ampc_solve_p50_ms`` / ``ampc_solve_p99_ms``: wall time of the persistent Clarabel solve
  (update of P, q, b and the interior-point iterations) per MPC cycle;
* ``ampc_cycle_p99_ms``: one whole MPC cycle inside :meth:`AmpcController.step` (error state,
  re-linearisation and discretisation, the extra linearisations along the horizon, observer,
  reference, condensing, solve) of the shipped configuration (the package YAML);
* ``ampc_paper_form_cycle_p99_ms`` / ``ampc_paper_form_cycle_cpu_p99_ms``: the same cycle with
  one linearisation per cycle (``ltv_points: 0``, the paper's form), in the same invocation, so
  the price of the successive linearisation reads as a ratio against it;
* ``ampc_cycle_p99_block_median_ms`` / ``ampc_cycle_p99_block_max_ms`` (and the paper form's
  block median): the timed cycles split into blocks of :data:`BLOCK_CYCLES`, the median and the
  largest of the blocks' p99 (see :data:`BLOCK_CYCLES` for why);
* ``ampc_cycle_cpu_p50_ms`` / ``ampc_cycle_cpu_p99_ms``: the same cycle's CPU time on the
  calling thread (``time.thread_time``): on a machine shared with other work the wall-clock
  tail also holds the time the scheduler gave other processes; the CPU time is what the cycle
  itself costs;
* ``ampc_vs_do_mpc_speedup``: median wall time of do-mpc (CasADi + IPOPT) solving the same QP
  (same model, horizons, weights, limits, states and references; :mod:`refuel_ampc_node.
  do_mpc_peer`) over the median time this package takes to condense and solve it; the first
  increments of both are compared (``ampc_vs_do_mpc_max_du_diff_rad``) so that a speed-up of
  different problems cannot pass unnoticed. do-mpc is the optional extra ``.[all]``: without it
  the metric is left out and a line on stderr says it is not available.

The closed loop the timings come from: the AMPC flying the NumPy receiver model (the JSBSim
plant costs more than the controller and is benchmarked by refuel_sim_node) behind a drogue that
oscillates ±0.8 m at 0.15-0.2 Hz, 50 Hz ticks, MPC cycles at the controller's dt_s.
"""

from __future__ import annotations

import math
import sys
import time
import warnings
from dataclasses import replace

import numpy as np
import numpy.typing as npt
from refuel_core.records import DrogueState
from refuel_sim_node.jsbsim_plant import PlantParams
from refuel_sim_node.numpy_plant import NumpyPlant

from refuel_ampc_node import do_mpc_peer
from refuel_ampc_node.controller import AmpcController
from refuel_ampc_node.params import AmpcParams, load_ampc_params
from refuel_ampc_node.qp import CondensedQpBuilder
from refuel_ampc_node.solvers import ClarabelBackend

FloatArray = npt.NDArray[np.float64]

#: Lockstep tick of the closed loop [s] (the scenarios' control period).
TICK_S = 0.02
#: Drogue motion of the benchmark loop: amplitude [m] and frequencies [Hz] of the paper's
#: "whipping" scale (paper §5.3.1: about ±0.8 m).
DROGUE_AMPLITUDE_M = 0.8
DROGUE_FREQ_Y_HZ = 0.15
DROGUE_FREQ_Z_HZ = 0.2
#: Initial offset of the drogue ahead of the probe tip, tanker frame NED-aligned [m].
DROGUE_START_AHEAD_M = 30.0
#: MPC cycles flown before the timed ones in each process (not counted): the first ~100 cycles
#: of a fresh interpreter run about 30 % slower (median 1.96 against 1.48 ms, measured), the cost
#: of first calls (lazy imports, allocator growth, cold caches), not of the steady cycle the
#: MPC period (dt_s, 100 ms) bounds; later loops in the same process show no such start.
WARM_UP_CYCLES = 150
#: Timed cycles per block for the block statistics (``*_p99_block_median_ms``): 200 cycles
#: are 20 s of docking, and a block's p99 rests on its 2 slowest cycles. On these shared 2-core
#: machines the host slows whole stretches of seconds (every part of the cycle at once, the
#: compiled Clarabel solve included, and the thread's CPU time as much as its wall time:
#: measured), so the median over blocks of each block's p99 is the cycle's own tail and the
#: largest block's p99 the machine's worst stretch.
BLOCK_CYCLES = 200


def _drogue(t: float, origin: FloatArray, v_nom: FloatArray) -> DrogueState:
    wy, wz = 2 * math.pi * DROGUE_FREQ_Y_HZ, 2 * math.pi * DROGUE_FREQ_Z_HZ
    a = DROGUE_AMPLITUDE_M
    off = np.array([0.0, a * math.sin(wy * t), a * math.sin(wz * t)])
    vel = np.array([0.0, a * wy * math.cos(wy * t), a * wz * math.cos(wz * t)])
    return DrogueState(t_s=t, pos_ned_m=origin + v_nom * t + off, vel_ned_mps=v_nom + vel)


def closed_loop_setup(
    params: AmpcParams | None = None, ahead_m: float = DROGUE_START_AHEAD_M
) -> tuple[AmpcController, NumpyPlant, FloatArray, FloatArray]:
    """The benchmark's closed loop, not yet reset: controller, NumPy plant at ``TICK_S``, the
    oscillating drogue's origin (3,) ``ahead_m`` ahead of the probe [m NED] and its nominal
    velocity (3,) [m/s] (pass both to :func:`_drogue`)."""
    ctrl = AmpcController(params if params is not None else AmpcParams())
    plant = NumpyPlant(params=PlantParams(control_period_s=TICK_S))
    v_nom = ctrl.model.operating_point.v_nom_ned_mps
    origin = plant.state.probe_tip_ned_m + np.array([ahead_m, 0.0, 0.0])
    return ctrl, plant, origin, v_nom


def closed_loop_timings(cycles: int, params: AmpcParams | None = None) -> dict[str, FloatArray]:
    """Per-cycle wall times [ms] (solve, cycle, linearise, build) of ``cycles`` MPC cycles."""
    ctrl, plant, origin, v_nom = closed_loop_setup(params)
    rec = plant.state
    drogue = _drogue(0.0, origin, v_nom)
    ctrl.reset(rec, drogue)
    out: dict[str, list[float]] = {"solve": [], "cycle": [], "cycle_cpu": [], "linearise": [],
                                   "build": []}
    while len(out["cycle"]) < cycles:
        cmd = ctrl.step(rec, drogue)
        diag = ctrl.last_diagnostics
        if diag is not None and diag.t_s == rec.t_s:
            out["cycle"].append(diag.cycle_time_ms)
            out["cycle_cpu"].append(diag.cycle_cpu_time_ms)
            out["linearise"].append(diag.linearise_time_ms)
            out["build"].append(diag.build_time_ms)
            if math.isfinite(diag.solve_time_ms):
                out["solve"].append(diag.solve_time_ms)
        rec = plant.step(cmd.command)
        drogue = _drogue(rec.t_s, origin, v_nom)
    return {k: np.asarray(v) for k, v in out.items()}


def do_mpc_comparison(samples: int, seed: int = 0) -> dict[str, float] | None:
    """Median do-mpc and AMPC times [ms] on the same problems, their ratio and the largest
    difference of the first increments; None when do-mpc is not installed."""
    if not do_mpc_peer.available():
        return None
    params = AmpcParams()
    ctrl = AmpcController(params)
    model = ctrl.model.trim_model()
    builder: CondensedQpBuilder = ctrl.builder
    backend = ClarabelBackend(n_vars=builder.nz, cumulative=builder.cumulative,
                              time_limit_s=1.0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        peer = do_mpc_peer.DoMpcPeer(
            model, np_steps=builder.np_steps, nc_steps=builder.nc_steps,
            q_diag=np.array(params.q_diag), r_diag=np.array(params.r_increment),
            u_min=builder.u_min, u_max=builder.u_max, du_max=builder.du_max,
        )
    rng = np.random.default_rng(seed)
    ny = model.c.shape[0]
    ours, theirs, diffs = [], [], []
    for _ in range(samples):
        x0 = rng.normal(size=13) * np.array([1, 1, 1, .05, .05, .05, .05, .03, .05, .05, 3, 1, 1])
        u_prev = rng.uniform(builder.u_min, builder.u_max) * 0.5
        w = rng.normal(size=13) * 0.01
        y_ref = np.zeros((builder.np_steps, ny))
        y_ref[:, 0:3] = rng.normal(size=3) * np.array([3.0, 1.0, 1.0])
        start = time.perf_counter()
        built = builder.build(model.a, model.b, model.c, w, x0, u_prev, y_ref, model.b_delta)
        if built.problem is None:
            raise RuntimeError(f"benchmark QP could not be built: {built.reason}")
        sol = backend.solve(built.problem)
        ours.append(time.perf_counter() - start)
        if sol.du is None:
            raise RuntimeError(f"Clarabel failed on a benchmark QP: {sol.status}")
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            du_peer, t_peer = peer.solve(x0, u_prev, w, y_ref)
        theirs.append(t_peer)
        diffs.append(float(np.max(np.abs(du_peer - sol.du[: builder.nu]))))
    ours_ms = float(np.median(ours)) * 1e3
    theirs_ms = float(np.median(theirs)) * 1e3
    return {
        "ampc_vs_do_mpc_speedup": theirs_ms / ours_ms,
        "ampc_do_mpc_solve_p50_ms": theirs_ms,
        "ampc_build_solve_p50_ms": ours_ms,
        "ampc_vs_do_mpc_max_du_diff_rad": max(diffs),
    }


def block_p99_ms(times_ms: FloatArray, block: int = BLOCK_CYCLES) -> tuple[float, float]:
    """(median, max) over consecutive blocks of ``block`` samples of each block's p99 [ms]
    (one block when there are fewer samples)."""
    n_blocks = max(1, len(times_ms) // block)
    size = len(times_ms) // n_blocks
    p99 = [float(np.percentile(times_ms[i * size:(i + 1) * size], 99)) for i in range(n_blocks)]
    return float(np.median(p99)), max(p99)


def run_benchmarks(quick: bool) -> dict[str, float]:
    """The AMPC's metrics; ``quick`` runs fewer cycles (seconds instead of about a minute)."""
    cycles = 150 if quick else 2000
    shipped = load_ampc_params()
    closed_loop_timings(20 if quick else WARM_UP_CYCLES, shipped)
    timings = closed_loop_timings(cycles, shipped)
    paper_form = closed_loop_timings(cycles, replace(shipped, ltv_points=0))
    metrics = {
        "ampc_solve_p50_ms": float(np.percentile(timings["solve"], 50)),
        "ampc_solve_p99_ms": float(np.percentile(timings["solve"], 99)),
        "ampc_cycle_p50_ms": float(np.percentile(timings["cycle"], 50)),
        "ampc_cycle_p99_ms": float(np.percentile(timings["cycle"], 99)),
        "ampc_cycle_cpu_p50_ms": float(np.percentile(timings["cycle_cpu"], 50)),
        "ampc_cycle_cpu_p99_ms": float(np.percentile(timings["cycle_cpu"], 99)),
        "ampc_linearise_p50_ms": float(np.percentile(timings["linearise"], 50)),
        "ampc_build_p50_ms": float(np.percentile(timings["build"], 50)),
        "ampc_paper_form_cycle_p99_ms": float(np.percentile(paper_form["cycle"], 99)),
        "ampc_paper_form_cycle_cpu_p99_ms": float(np.percentile(paper_form["cycle_cpu"], 99)),
    }
    block_median, block_max = block_p99_ms(timings["cycle"])
    metrics["ampc_cycle_p99_block_median_ms"] = block_median
    metrics["ampc_cycle_p99_block_max_ms"] = block_max
    metrics["ampc_paper_form_cycle_p99_block_median_ms"] = block_p99_ms(paper_form["cycle"])[0]
    comparison = do_mpc_comparison(5 if quick else 30)
    if comparison is None:
        print("ampc_vs_do_mpc_speedup: not available (do-mpc and casadi are the optional extra: "
              "pip install -e '.[all]')", file=sys.stderr)
    else:
        metrics.update(comparison)
    return metrics


if __name__ == "__main__":
    for name, value in run_benchmarks(quick="--quick" in sys.argv).items():
        print(f"{name:36s} {value:.6g}")
