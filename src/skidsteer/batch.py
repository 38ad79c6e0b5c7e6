"""Batched Coulomb runs: N parameter sets or N input schedules at once, compiled and parallel.

Each run is the fixed-step RK4 of :func:`skidsteer.fast.rk4_path` over the model's own
:func:`skidsteer.model.rhs` (compiled by :func:`skidsteer.fast.jit`); the runs are spread
over all cores with ``numba.prange``. Steps are of at most ``dt`` and land on the output grid
and on the schedule's switch times, so no step straddles a switch.

Parameter sets are keyed by dotted vehicle paths (those the Coulomb model reads,
:data:`PARAMETERS`), e.g. ``{"tyre.friction_coefficient": array, "mass.mass": array}``.

Step size: the smoothed Coulomb sign makes a sliding contact a first-order lag with time
constant ``ε/(1.5 µ g)`` ≈ 1.4 ms (:class:`~skidsteer.model.CoulombOptions`); RK4's stability
bound is ``2.79 τ`` ≈ 3.8 ms, and ``dt = 1 ms`` keeps the curve run within 1 mm of the
adaptive reference (see ``docs/performance.md`` for the step study).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from . import fast
from .fast import rk4_path
from .model import CoulombParams, make_params
from .scenarios import InitialState, Scenario, prepare_run
from .simulate import MODELS, time_grid
from .terrain import Plane
from .vehicle import ParameterError, Vehicle

PARAMETERS: dict[str, str] = {
    "mass.mass": "m", "mass.izz": "izz", "geometry.cg_to_front_axle": "a",
    "geometry.cg_to_rear_axle": "b", "geometry.track": "half_track",
    "geometry.cg_height": "h", "geometry.wheel_radius": "r",
    "tyre.friction_coefficient": "mu", "tyre.rolling_resistance": "fr",
    "drive.max_side_torque": "tau_max", "drive.no_load_speed": "v0",
}
"""Dotted vehicle paths a batch may vary, and the :class:`~skidsteer.model.CoulombParams`
field each sets (``geometry.track`` sets ``half_track = track/2``)."""

END_NAMES = ("x", "y", "yaw", "vx", "vy", "wz")

prange = range
"""The kernel's parallel loop: ``numba.prange`` once compiled (:func:`skidsteer.fast.jit`)."""


@dataclass
class BatchResult:
    """Results of :func:`simulate_batch`.

    Attributes
    ----------
    params : dict of (N,) arrays, the varied parameters by dotted path.
    end_states : (N, 6) final state, :data:`skidsteer.model.STATE_NAMES` (m, rad, m/s, rad/s).
    distance : (N,) CG displacement start to end in the plane, m.
    heading : (N,) final heading, rad.
    t : (M,) output times, s, or None. states : (N, M, 6) sampled states, or None.
    dt : RK4 step, s.
    """

    params: dict[str, np.ndarray]
    end_states: np.ndarray
    distance: np.ndarray
    heading: np.ndarray
    t: np.ndarray | None
    states: np.ndarray | None
    dt: float

    def columns(self) -> dict[str, np.ndarray]:
        """Flat named columns: the varied parameters, end state ``end_*``, metrics."""
        cols = dict(self.params)
        cols.update({f"end_{n}": self.end_states[:, i] for i, n in enumerate(END_NAMES)})
        cols["distance"], cols["heading"] = self.distance, self.heading
        return cols


def batch_kernel(x0s, prm, n_iter, tgrids, nts, stores, restarts, dt, times, lefts, rights, nss,
                 linear, locked, ends, status, traj):
    """Run ``prm.shape[0]`` RK4 runs in parallel (rows of 1-row inputs are shared by all)."""
    n = prm.shape[0]
    for i in prange(n):
        j = np.int64(i)  # prange's index may be unsigned; min(uint, int) would be a float
        gi = min(j, tgrids.shape[0] - 1)
        si = min(j, times.shape[0] - 1)
        xi = min(j, x0s.shape[0] - 1)
        r = prm[i]
        p = CoulombParams(r[0], r[1], r[2], r[3], r[4], r[5], r[6], r[7], r[8], r[9], r[10],
                          r[11], r[12], r[13], r[14], r[15], r[16], n_iter)
        st, y = rk4_path(x0s[xi], tgrids[gi, :nts[gi]], stores[gi, :nts[gi]],
                         restarts[gi, :nts[gi]], dt,
                         times[si, :nss[si]], lefts[si, :nss[si]], rights[si, :nss[si]],
                         linear[si], locked[si], p, traj[i])
        ends[i] = y
        status[i] = st


@functools.cache
def _kernel(parallel: bool):
    fast.kernels()  # compiles rk4_path, which the batch kernel calls
    return fast.jit(batch_kernel, parallel=parallel)


def _param_table(vehicle: Vehicle, terrain: Plane, options, samples: dict) -> tuple:
    base = make_params(vehicle, terrain, options)
    lengths = {k: len(np.atleast_1d(v)) for k, v in samples.items()}
    if len(set(lengths.values())) > 1:
        raise ParameterError(f"param_samples: arrays of different lengths {lengths}")
    n = next(iter(lengths.values())) if lengths else 1
    prm = np.tile(np.array(base[:-1], dtype=float), (n, 1))
    fields = CoulombParams._fields
    for key, values in samples.items():
        if key not in PARAMETERS:
            raise ParameterError(f"param_samples[{key!r}]: not a parameter of the Coulomb "
                                 f"model; allowed: {sorted(PARAMETERS)}")
        arr = np.asarray(values, dtype=float).reshape(-1)
        if np.isnan(arr).any():
            raise ParameterError(f"param_samples[{key!r}]: contains nan")
        for v in (arr.min(), arr.max()):  # the rules are thresholds: the extremes decide
            vehicle.with_changes(**{key: float(v)})
        col = fields.index(PARAMETERS[key])
        prm[:, col] = arr / 2 if key == "geometry.track" else arr
    return prm, base.n_iter, n


def _schedule_table(schedules) -> tuple:
    rows = [fast.schedule_arrays(s) for s in schedules]
    k = max(len(r[0]) for r in rows)
    times = np.zeros((len(rows), k))
    lefts, rights = np.zeros_like(times), np.zeros_like(times)
    for i, (t, left, right, _) in enumerate(rows):
        times[i, :len(t)], lefts[i, :len(t)], rights[i, :len(t)] = t, left, right
    nss = np.array([len(r[0]) for r in rows], dtype=np.int64)
    linear = np.array([r[3] for r in rows], dtype=np.bool_)
    locked = np.array([s.mode == "hold" for s in schedules], dtype=np.bool_)
    return times, lefts, rights, nss, linear, locked


def _step_grids(schedules, duration, output_dt):
    out = time_grid(0.0, duration, output_dt)
    grids = []
    for s in schedules:
        extra = [b for b in s.breakpoints if 0 < b < duration]
        g = np.union1d(out, extra) if extra else out
        grids.append((g, np.isin(g, out), np.isin(g, extra)))
    m = max(len(g[0]) for g in grids)
    tg = np.zeros((len(grids), m))
    st, rs = np.zeros((len(grids), m), dtype=np.bool_), np.zeros((len(grids), m), dtype=np.bool_)
    for i, (g, keep, restart) in enumerate(grids):
        tg[i, :len(g)], st[i, :len(g)], rs[i, :len(g)] = g, keep, restart
    return out, tg, st, rs, np.array([len(g[0]) for g in grids], dtype=np.int64)


def simulate_batch(vehicle: Vehicle | None = None, scenario: Scenario | str | None = None,
                   param_samples: dict | None = None, *, inputs=None,
                   terrain: Plane | None = None, duration: float | None = None,
                   initial: InitialState | None = None, dt: float = 1e-3,
                   output_dt: float = 0.01, options=None, trajectories: bool = False,
                   parallel: bool = True) -> BatchResult:
    """Run the Coulomb model for N parameter sets and/or N input schedules.

    Parameters
    ----------
    vehicle, scenario, terrain, duration, initial, options : as
        :func:`skidsteer.simulate.simulate` (one run's settings shared by all).
    param_samples : dict mapping dotted paths (:data:`PARAMETERS`) to (N,) arrays.
    inputs : one schedule for all, or a sequence of N schedules (torque or hold).
    dt : RK4 step, s. output_dt : spacing of the stored samples, s (also the step grid).
    trajectories : also return the sampled states, (N, M, 6).
    parallel : spread the runs over all cores (``numba.prange``); False runs them in the
        calling thread (without the GIL), for callers that parallelise themselves.

    Returns
    -------
    BatchResult

    Raises
    ------
    ImportError
        Without numba. ParameterError: bad input. SimulationError: a run went non-finite.
    """
    kernel = _kernel(parallel)
    samples = dict(param_samples or {})
    schedules = list(inputs) if isinstance(inputs, (list, tuple)) else None
    run = prepare_run(vehicle, scenario, schedules[0] if schedules else inputs, terrain,
                      duration, initial)
    vehicle, one, terrain = run.vehicle, run.inputs, run.terrain
    duration, initial = run.duration, run.initial
    schedules = schedules or [one]
    for name, val in (("output_dt", output_dt), ("dt", dt)):
        if not (isinstance(val, (int, float)) and math.isfinite(val) and val > 0):
            raise ParameterError(f"{name} = {val!r} s: must be positive and finite")
    prm, n_iter, n = _param_table(vehicle, terrain, options, samples)
    if len(schedules) > 1:
        if samples and n != len(schedules):
            raise ParameterError(f"inputs: {len(schedules)} schedules for {n} parameter sets")
        if not samples:
            prm, n = np.tile(prm[0], (len(schedules), 1)), len(schedules)
    times, lefts, rights, nss, linear, locked = _schedule_table(schedules)
    t_out, tg, st, rs, nts = _step_grids(schedules, duration, output_dt)
    x0 = MODELS["coulomb"].x0(initial, terrain, vehicle)[None, :]
    ends = np.empty((n, 6))
    status = np.zeros(n, dtype=np.int64)
    traj = np.empty((n, len(t_out), 6)) if trajectories else np.empty((n, 1, 6))
    if not trajectories:
        st = np.zeros_like(st)
    kernel(x0, prm, n_iter, tg, nts, st, rs, float(dt), times, lefts, rights, nss, linear, locked,
           ends, status, traj)
    bad = np.flatnonzero(status != fast.OK)
    if bad.size or not np.all(np.isfinite(ends)):
        from .simulate import SimulationError

        i = int(bad[0]) if bad.size else int(np.flatnonzero(~np.isfinite(ends).all(1))[0])
        raise SimulationError(f"batch run {i}: non-finite derivative or state")
    d = np.hypot(ends[:, 0] - x0[0, 0], ends[:, 1] - x0[0, 1])
    params = {k: np.asarray(v, dtype=float).reshape(-1) for k, v in samples.items()}
    return BatchResult(params=params, end_states=ends, distance=d, heading=ends[:, 2].copy(),
                       t=t_out if trajectories else None,
                       states=traj if trajectories else None, dt=float(dt))
