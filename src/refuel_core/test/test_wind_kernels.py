"""The compiled wind kernels against the NumPy formulation they replace (kept here only).

The references are the sources' NumPy code as it was before the kernels; the kernels evaluate
the same expressions in the same order with the same BLAS products, so they agree to the bit.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
import pytest
from refuel_core.tanker import TankerTrack
from refuel_core.wind.dryden import DrydenParams, DrydenTurbulence
from refuel_core.wind.wake import BurnhamHallockWake

FloatArray = npt.NDArray[np.float64]

#: Points per sample: the hose's 21 masses, and a few for the plant's wing stations.
POINT_COUNTS = (1, 2, 5, 21)
#: Samples per point count and time.
SAMPLES = 20
#: Scatter of the sample points about the hose's region behind the tanker [m].
SCATTER_M = 15.0
#: Times at which the wake is sampled [s] (it moves with the tanker).
TIMES_S = (0.0, 3.7, 41.0)
#: Tanker tracks of the samples [rad] (north, and an oblique one).
TRACKS_RAD = (0.0, 0.7)


def ref_wake(wake: BurnhamHallockWake, pts: FloatArray, t_s: float) -> FloatArray:
    q = pts @ wake._lin
    q += wake._c0 + (wake.tanker.airspeed_mps * t_s) * wake._c1
    d = q[:, 0]
    e = q[:, 1:].reshape(-1, 2, 2)
    e2 = e * e
    r2_rc2 = e2[:, :, 0] + e2[:, :, 1]
    r2_rc2 += wake._rc2_m2
    if d.min() >= wake._onset_length_m:
        k = wake._signed_gamma_over_2pi / r2_rc2
    else:
        u = np.minimum(np.maximum(d * wake._inv_onset_m, 0.0), 1.0)
        k = ((u * u) * (3.0 - 2.0 * u))[:, None] * wake._signed_gamma_over_2pi / r2_rc2
    out: FloatArray = (k[:, :, None] * e).reshape(-1, 4) @ wake._terms_to_ned
    return out


def ref_dryden(turbulence: DrydenTurbulence, pts: FloatArray) -> FloatArray:
    x = pts @ turbulence._dir_grid
    i = np.floor(x)
    frac = x - i
    rows = turbulence._table[i.astype(np.intp) & turbulence._mask]
    out: FloatArray = rows[:, :3] + rows[:, 3:] * frac[:, None]
    return out


def _points(rng: np.random.Generator, tanker: TankerTrack, t_s: float, n: int) -> FloatArray:
    """``n`` points (n, 3) NED [m] scattered about 5-40 m behind the tanker at ``t_s``, some
    ahead of the wing's wake onset."""
    behind = rng.uniform(-5.0, 40.0, size=n)
    offsets = np.column_stack(
        [-behind, rng.normal(scale=SCATTER_M, size=n), rng.normal(scale=0.3 * SCATTER_M, size=n)]
    )
    return np.array([tanker.point_ned_m(o, t_s) for o in offsets])


@pytest.mark.parametrize("track_rad", TRACKS_RAD)
def test_wake_kernel_equals_numpy(track_rad: float) -> None:
    tanker = TankerTrack(track_rad=track_rad)
    wake = BurnhamHallockWake(tanker)
    rng = np.random.default_rng(1)
    for t_s in TIMES_S:
        for n in POINT_COUNTS * SAMPLES:
            pts = _points(rng, tanker, t_s, n)
            np.testing.assert_array_equal(
                wake.velocity_ned_mps(pts, t_s), ref_wake(wake, pts, t_s)
            )


@pytest.mark.parametrize("track_rad", TRACKS_RAD)
def test_dryden_kernel_equals_numpy(track_rad: float) -> None:
    tanker = TankerTrack(track_rad=track_rad)
    turbulence = DrydenTurbulence(DrydenParams(seed=3), tanker)
    rng = np.random.default_rng(2)
    for t_s in TIMES_S:
        for n in POINT_COUNTS * SAMPLES:
            pts = _points(rng, tanker, t_s, n)
            np.testing.assert_array_equal(
                turbulence.velocity_ned_mps(pts, t_s), ref_dryden(turbulence, pts)
            )


def test_dryden_fields_of_one_seed_are_shared_and_read_only() -> None:
    tanker = TankerTrack()
    a = DrydenTurbulence(DrydenParams(seed=4), tanker)
    b = DrydenTurbulence(DrydenParams(seed=4), tanker)
    c = DrydenTurbulence(DrydenParams(seed=5), tanker)
    assert a._table is b._table and a._table is not c._table
    assert not a._table.flags.writeable and not a._track_components.flags.writeable
