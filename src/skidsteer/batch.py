"""Batched runs: N parameter sets and/or N input schedules of one model, compiled and parallel.

Every run is the compiled backend's own integration (:mod:`skidsteer.backends.compiled`): the
model's ``rhs`` under an integrator of :mod:`skidsteer.integrate`, one run per
``numba.prange`` iteration, so the runs spread over all cores. Each run's parameters come from
the model's own ``params`` of the vehicle with the sample's changes
(:meth:`~skidsteer.vehicle.Vehicle.with_changes`, which validates them), so a batch run is the
single run of the same vehicle, step for step.

Methods: ``"RK45"`` (default: adaptive, every run to its tolerance; nothing to tune),
``"ROS"`` (adaptive Rosenbrock, for stiff inputs) and ``"RK4"`` (fixed step ``dt`` with the
accuracy guard of :func:`skidsteer.integrate.rk4`: a run whose step is too large for the
tolerances is refused, not returned wrong).
"""

from __future__ import annotations

import dataclasses
import functools
import math
import threading
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from . import integrate as _integrate
from . import models as _models
from .backends import SimulationError, evaluation_cap, time_grid
from .backends import compiled as _compiled
from .contact import MODE_CODES, ContactParams
from .scenarios import InitialState, Scenario, check_run_size, prepare_run
from .terrain import Plane
from .vehicle import ParameterError, Vehicle


def _numeric_paths() -> tuple[str, ...]:
    from .vehicle import Contact, Drive, Geometry, MassProperties, Motor, TyreGround

    out = []
    for table, cls in (("geometry", Geometry), ("mass", MassProperties), ("tyre", TyreGround),
                       ("drive", Drive), ("contact", Contact), ("motor", Motor)):
        for f in dataclasses.fields(cls):
            if f.type in ("float", "int", float, int):
                out.append(f"{table}.{f.name}")
    return tuple(out)


PARAMETERS = _numeric_paths()
"""Dotted vehicle paths a batch may vary (every numeric field of the vehicle file)."""

prange = range
"""The kernel's parallel loop: ``numba.prange`` once compiled (:func:`skidsteer.backends.compiled.jit`)."""

BATCH_MODELS = ("coulomb", "slip")
"""Models with a batch path (the listing is a reproduction of one printed run)."""


@dataclass
class BatchResult:
    """Results of :func:`simulate_batch`.

    Attributes
    ----------
    params : dict of (N,) arrays, the varied parameters by dotted path.
    end_states : (N, n) final state (the model's ``state_names``, SI).
    state_names : tuple of the state names.
    distance : (N,) CG displacement start to end in the plane, m.
    heading : (N,) final heading, rad.
    t : (M,) output times, s, or None. states : (N, M, n) sampled states, or None.
    evaluations : (N,) right-hand-side evaluations of each run.
    method : the integrator.
    """

    params: dict[str, np.ndarray]
    end_states: np.ndarray
    state_names: tuple[str, ...]
    distance: np.ndarray
    heading: np.ndarray
    t: np.ndarray | None
    states: np.ndarray | None
    evaluations: np.ndarray
    method: str

    def columns(self) -> dict[str, np.ndarray]:
        """Flat named columns: the varied parameters, end state ``end_*``, metrics."""
        cols = dict(self.params)
        cols.update({f"end_{n}": self.end_states[:, i] for i, n in enumerate(self.state_names)})
        cols["distance"], cols["heading"] = self.distance, self.heading
        return cols


def params_from_row(r, law, drive, n_iter):
    """:class:`~skidsteer.contact.ContactParams` from a float row (field order) and its
    integer codes, inside compiled code (``tests/test_batch.py`` checks the field order)."""
    return ContactParams(r[0], r[1], r[2], r[3], r[4], r[5], r[6], r[7], r[8], r[9], law,
                         r[11], r[12], r[13], r[14], r[15], r[16], r[17], r[18], r[19], drive,
                         r[21], r[22], r[23], r[24], r[25], r[26], r[27], r[28], r[29], r[30],
                         r[31], r[32], n_iter, r[34])


def batch_kernel(x0s, prm, law, drive, n_iter, edges, n_edges, ts, n_ts, times, lefts, rights,
                 nss, linear, modes, h, rtol, atol, cap, method, jlo, jhi, ends, status, evals,
                 traj, store, done):
    """Run ``prm.shape[0]`` runs in parallel (rows of 1-row tables are shared by all);
    ``done[i]`` is set to 1 when run ``i`` has finished (read by a progress thread)."""
    n = prm.shape[0]
    nx = x0s.shape[1]
    for i in prange(n):
        j = np.int64(i)
        si = min(j, times.shape[0] - 1)
        xi = min(j, x0s.shape[0] - 1)
        p = params_from_row(prm[i], law, drive, n_iter)
        ctx = (times[si, :nss[si]], lefts[si, :nss[si]], rights[si, :nss[si]], linear[si],
               modes[si], p)
        out = np.empty((n_ts[si], nx))
        stats = np.zeros(8)
        if method == 0:
            st = dp45_kernel(ctx, x0s[xi], edges[si, :n_edges[si]], ts[si, :n_ts[si]], out,  # noqa: F821
                             stats, rtol, atol, cap)
        elif method == 1:
            st = ros_kernel(ctx, x0s[xi], edges[si, :n_edges[si]], ts[si, :n_ts[si]], out,  # noqa: F821
                            stats, rtol, atol, jlo, jhi, not linear[si], cap)
        else:
            st = rk4_kernel(ctx, x0s[xi], edges[si, :n_edges[si]], ts[si, :n_ts[si]], out,  # noqa: F821
                            stats, h, rtol, atol, 8)
            if st == 0 and stats[5] > 1.0:
                st = 4  # the step is too large for the tolerances
        ends[i] = out[n_ts[si] - 1]
        status[i] = st
        evals[i] = stats[0]
        if store:
            traj[i, :n_ts[si]] = out
        done[i] = 1


_METHOD_CODES = {"RK45": 0, "ROS": 1, "RK4": 2}
METHODS = tuple(_METHOD_CODES)


def _not_selected(ctx, y0, edges, ts, out, stats, a, b, c, *rest):
    """Stands in for the integrators a batch does not use, so that only the selected one is
    compiled (each costs seconds of numba compilation)."""
    return 3


_KERNEL_NAMES = {"RK45": ("dp45_kernel", "dp45"), "ROS": ("ros_kernel", "ros"),
                 "RK4": ("rk4_kernel", "rk4")}


@functools.cache
def _kernel(model_name: str, method: str, parallel: bool):
    model = _models.get(model_name)
    k = _compiled.kernels(model)
    stub = _compiled.jit(_not_selected)
    bound = {name: stub for name, _ in _KERNEL_NAMES.values()}
    name, kernel = _KERNEL_NAMES[method]
    bound[name] = _integrate.bind(kernel, k.derivative, compiled=True, key=_compiled.digest())
    bound["params_from_row"] = _compiled.jit(params_from_row)
    return _compiled.jit(batch_kernel, bound, name=f"batch_{model_name}_{kernel}",
                         parallel=parallel)


def _with_progress(kernel, args, done, progress, every):
    """Run ``kernel(*args)`` while a watcher thread reports ``progress(done.sum(), n)``."""
    stop = threading.Event()

    def watch():
        while not stop.wait(every):
            progress(int(done.sum()), done.shape[0])

    watcher = threading.Thread(target=watch, daemon=True)
    watcher.start()
    try:
        kernel(*args)
    finally:
        stop.set()
        watcher.join()
    progress(int(done.sum()), done.shape[0])


def _pad(rows, dtype=float):
    k = max(len(r) for r in rows)
    out = np.zeros((len(rows), k), dtype=dtype)
    for i, r in enumerate(rows):
        out[i, :len(r)] = r
    return out, np.array([len(r) for r in rows], dtype=np.int64)


def simulate_batch(vehicle: Vehicle | None = None, scenario: Scenario | str | None = None,
                   param_samples: dict | None = None, *, inputs=None, model: str = "coulomb",
                   terrain: Plane | None = None, duration: float | None = None,
                   initial: InitialState | None = None, method: str = "RK45",
                   rtol: float = 1e-6, atol: float = 1e-9, dt: float = 1e-3,
                   output_dt: float = 0.01, options=None, trajectories: bool = False,
                   parallel: bool = True, max_evaluations: int | None = None,
                   progress: Callable[[int, int], None] | None = None,
                   progress_every: float = 0.5) -> BatchResult:
    """Run ``model`` for N parameter sets and/or N input schedules.

    Parameters
    ----------
    vehicle, scenario, terrain, duration, initial, options : as
        :func:`skidsteer.simulate.simulate` (one run's settings shared by all).
    param_samples : dict mapping dotted vehicle paths (:data:`PARAMETERS`) to (N,) arrays.
    inputs : one schedule for all, or a sequence of N schedules (any one input mode).
    model : ``"coulomb"`` or ``"slip"``.
    method : ``"RK45"``, ``"ROS"`` or ``"RK4"`` (step ``dt``, s, guarded).
    rtol, atol : tolerances (of the adaptive methods, and of RK4's guard).
    output_dt : spacing of the stored samples, s.
    trajectories : also return the sampled states, (N, M, n).
    parallel : spread the runs over all cores (``numba.prange``); False runs them in the
        calling thread (without the GIL), for callers that parallelise themselves.
    progress : ``f(done, total)`` in runs, called from a watcher thread every
        ``progress_every`` seconds while the runs go (the kernel releases the GIL), and once
        at the end from the calling thread.

    Raises
    ------
    ImportError
        Without numba. ParameterError: bad input. SimulationError: a run failed (its index
        and why).
    """
    if model not in BATCH_MODELS:
        raise ParameterError(f"model = {model!r}: a batch runs one of {list(BATCH_MODELS)}")
    if method not in _METHOD_CODES:
        raise ParameterError(f"method = {method!r}: a batch runs one of {list(_METHOD_CODES)}")
    m = _models.get(model)
    samples = {k: np.asarray(v, dtype=float).reshape(-1) for k, v in (param_samples or {}).items()}
    schedules = list(inputs) if isinstance(inputs, (list, tuple)) else None
    run = prepare_run(vehicle, scenario, schedules[0] if schedules else inputs, terrain,
                      duration, initial)
    vehicle, duration = run.vehicle, float(run.duration)
    schedules = schedules or [run.inputs]
    for name, val in (("output_dt", output_dt), ("dt", dt)):
        if not (isinstance(val, (int, float)) and math.isfinite(val) and val > 0):
            raise ParameterError(f"{name} = {val!r} s: must be positive and finite")
    for key, arr in samples.items():
        if key not in PARAMETERS:
            raise ParameterError(f"param_samples[{key!r}]: not a numeric vehicle field; "
                                 f"allowed: {sorted(PARAMETERS)}")
        if np.isnan(arr).any():
            raise ParameterError(f"param_samples[{key!r}]: contains nan")
    lengths = {len(a) for a in samples.values()}
    if len(lengths) > 1:
        raise ParameterError(f"param_samples: arrays of different lengths "
                             f"{ {k: len(a) for k, a in samples.items()} }")
    n = lengths.pop() if lengths else len(schedules)
    if len(schedules) > 1 and n != len(schedules):
        raise ParameterError(f"inputs: {len(schedules)} schedules for {n} parameter sets")
    check_run_size(duration, output_dt, dt, method, runs=n if trajectories else 1)
    modes = {s.mode for s in schedules}
    for s in schedules:
        if s.mode not in m.modes:
            raise ParameterError(f"inputs: mode {s.mode!r} is not available in model {model!r}")
        m.check_mode(vehicle, s.mode)
    rows = []
    first = m.params(vehicle, run.terrain, options)
    for i in range(n):
        if samples:
            v = vehicle.with_changes(**{k: float(a[i]) for k, a in samples.items()})
            rows.append(_compiled.flat_params(m.params(v, run.terrain, options)))
        else:
            rows.append(_compiled.flat_params(first))
    prm = np.array([[float(x) for x in r] for r in rows])
    sched = [_compiled.schedule_arrays(s) for s in schedules]
    times, nss = _pad([s[0] for s in sched])
    lefts, _ = _pad([s[1] for s in sched])
    rights, _ = _pad([s[2] for s in sched])
    linear = np.array([s[3] for s in sched], dtype=np.bool_)
    mode_arr = np.array([MODE_CODES[s.mode] for s in schedules], dtype=np.int64)
    grid = time_grid(0.0, duration, output_dt)
    edge_rows = [np.array([0.0] + [b for b in s.breakpoints if 0 < b < duration] + [duration])
                 for s in schedules]
    ts_rows = [np.unique(np.concatenate([grid, e])) for e in edge_rows]
    edges, n_edges = _pad(edge_rows)
    ts, n_ts = _pad(ts_rows)
    x0 = m.initial_state(run.initial, run.terrain, vehicle)[None, :]
    nx = x0.shape[1]
    ends = np.empty((n, nx))
    status = np.zeros(n, dtype=np.int64)
    evals = np.zeros(n)
    mt = ts.shape[1]
    traj = np.empty((n, mt, nx)) if trajectories else np.empty((n, 1, nx))
    kernel = _kernel(model, method, parallel)
    done = np.zeros(n, dtype=np.uint8)
    args = (x0, prm, int(first.law), int(first.drive), int(first.n_iter), edges, n_edges, ts,
            n_ts, times, lefts, rights, nss, linear, mode_arr, float(dt), float(rtol),
            float(atol), evaluation_cap(duration, max_evaluations), _METHOD_CODES[method],
            *_compiled.jacobian_columns(m), ends, status, evals, traj, trajectories, done)
    if progress is None:
        kernel(*args)
    else:
        _with_progress(kernel, args, done, progress, progress_every)
    bad = np.flatnonzero(status != _integrate.OK)
    if bad.size:
        i = int(bad[0])
        why = ("step too large for the tolerances (RK4 guard): lower dt or use RK45"
               if status[i] == 4 else _integrate.STATUS_NAMES[status[i]])
        raise SimulationError(f"batch run {i} of {n}: {why}")
    d = np.hypot(ends[:, 0] - x0[0, 0], ends[:, 1] - x0[0, 1])
    same_grid = len(modes) == 1 and len({len(r) for r in ts_rows}) == 1
    return BatchResult(params=samples, end_states=ends, state_names=m.state_names, distance=d,
                       heading=ends[:, 2].copy(),
                       t=ts_rows[0] if trajectories and same_grid else None,
                       states=traj if trajectories else None, evaluations=evals,
                       method=method)
