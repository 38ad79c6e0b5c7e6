"""Batched runs: N parameter sets and/or N input schedules of one model, compiled and parallel.

Every run is the compiled backend's own integration (:mod:`skidsteer.backends.compiled`): the
model's ``rhs`` under an integrator of :mod:`skidsteer.integrate`, the very kernel a single
run calls (:func:`skidsteer.backends.compiled.run_kernel`: nothing more to compile), called
from one worker thread per core; the kernels release the GIL, so the runs spread over all
cores, each thread taking the next run when it finishes one. Each run's parameters come from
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
import itertools
import math
import os
import threading
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from . import integrate as _integrate
from . import models as _models
from .backends import compiled as _compiled
from .backends import evaluation_cap
from .backends.common import sample_times, segment_edges
from .physics.contact import MODE_CODES
from .physics.terrain import Terrain
from .scenarios import InitialState, Scenario, check_run_size, prepare_run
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

BATCH_MODELS = ("coulomb", "slip", "body3d")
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
    status : (N,) each run's status, one of :data:`RUN_STATUS` (``"ok"``, ``"stalled"``:
        the evaluation cap reached, ``"failed"``: a non-finite state, a step too small, or
        a fixed step the accuracy guard refused). A run that is not ``"ok"`` has NaN in
        ``end_states``, ``distance``, ``heading`` and its sampled states: one bad run does
        not cost the others.
    reasons : (N,) why each run that is not ``"ok"`` failed (``""`` where it is), with the
        time it reached.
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
    status: np.ndarray
    reasons: np.ndarray

    @property
    def failed(self) -> np.ndarray:
        """Indices of the runs that are not ``"ok"``."""
        return np.flatnonzero(self.status != "ok")

    def columns(self) -> dict[str, np.ndarray]:
        """Flat named columns: the varied parameters, end state ``end_*``, metrics, and each
        run's ``status`` and ``reason``."""
        cols = dict(self.params)
        cols.update({f"end_{n}": self.end_states[:, i] for i, n in enumerate(self.state_names)})
        cols["distance"], cols["heading"] = self.distance, self.heading
        cols["status"], cols["reason"] = self.status, self.reasons
        return cols


METHODS = ("RK45", "ROS", "RK4")
STEP_TOO_LARGE = 4
"""Status of an RK4 run whose step the accuracy guard refused (beyond the kernels' codes)."""
RUN_STATUS = ("ok", "stalled", "failed")
"""A batch run's status (:attr:`BatchResult.status`)."""


def threads() -> int:
    """Worker threads of a parallel batch: the cores this process may run on."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not Linux
        return max(1, os.cpu_count() or 1)


def run_all(n: int, run_one: Callable[[int], None], workers: int,
            progress: Callable[[int, int], None] | None = None, every: float = 0.5) -> None:
    """``run_one(i)`` for ``i < n`` on ``workers`` threads that each take the next run as they
    finish one (the compiled kernels release the GIL, so the threads run on all cores and a
    slow run does not hold up a fixed share of the others); ``progress(done, n)`` every
    ``every`` seconds and at the end. An exception in a worker, or an interrupt of the
    caller, stops every worker before its next run and is raised here at once: the workers
    are daemon threads, so a Ctrl-C does not wait for the runs they are in (a compiled kernel
    does not return to Python before it ends; each runs on to its end or until the process
    exits, as :func:`skidsteer.backends.compiled.run_model`'s does)."""
    counter = itertools.count()
    counts = [0] * workers
    stop = threading.Event()
    finished = threading.Event()
    errors: list[BaseException] = []
    alive = [workers]
    lock = threading.Lock()

    def loop(w):
        while not stop.is_set():
            i = next(counter)
            if i >= n:
                return
            run_one(i)
            counts[w] += 1

    if workers == 1 and progress is None:
        loop(0)
        return

    def work(w):
        try:
            loop(w)
        except BaseException as e:  # noqa: BLE001 - handed to the caller, raised there
            errors.append(e)
            stop.set()
        finally:
            with lock:
                alive[0] -= 1
                if alive[0] == 0:
                    finished.set()

    for w in range(workers):
        threading.Thread(target=work, args=(w,), daemon=True, name=f"skidsteer-run-{w}").start()
    try:
        while not finished.wait(every):
            if errors:
                raise errors[0]
            if progress is not None:
                progress(sum(counts), n)
    finally:
        stop.set()
    if errors:
        raise errors[0]
    if progress is not None:
        progress(sum(counts), n)


def simulate_batch(vehicle: Vehicle | None = None, scenario: Scenario | str | None = None,
                   param_samples: dict | None = None, *, inputs=None, model: str = "coulomb",
                   terrain: Terrain | None = None, duration: float | None = None,
                   initial: InitialState | None = None, method: str = "RK45",
                   rtol: float | None = None, atol: float | None = None, dt: float = 1e-3,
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
    model : ``"coulomb"``, ``"slip"`` or ``"body3d"`` (any terrain; the others: a plane).
    method : ``"RK45"``, ``"ROS"`` or ``"RK4"`` (step ``dt``, s, guarded).
    rtol, atol : tolerances (of the adaptive methods, and of RK4's guard); default the
        model's (:attr:`~skidsteer.models.base.Model.tolerances`).
    output_dt : spacing of the stored samples, s.
    trajectories : also return the sampled states, (N, M, n).
    parallel : spread the runs over all cores (:func:`threads` worker threads); False runs
        them in the calling thread (without the GIL), for callers that parallelise
        themselves.
    progress : ``f(done, total)`` in runs, called from the calling thread every
        ``progress_every`` seconds while the runs go and once at the end.

    Returns
    -------
    BatchResult, every run in it: a run that stalls or fails is marked (``status``,
    ``reasons``) and NaN, the others are returned as they ran.

    Raises
    ------
    ImportError
        Without numba. ParameterError: bad input.
    """
    if model not in BATCH_MODELS:
        raise ParameterError(f"model = {model!r}: a batch runs one of {list(BATCH_MODELS)}")
    if method not in METHODS:
        raise ParameterError(f"method = {method!r}: a batch runs one of {list(METHODS)}")
    m = _models.get(model)
    rtol = m.tolerances[0] if rtol is None else rtol
    atol = m.tolerances[1] if atol is None else atol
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
    if samples:
        rows = [_compiled.flat_params(m.params(
            vehicle.with_changes(**{k: float(a[i]) for k, a in samples.items()}), run.terrain,
            options)) for i in range(n)]
    else:
        rows = [_compiled.flat_params(m.params(vehicle, run.terrain, options))] * n
    ctxs = []
    for sch in schedules:
        times, left, right, linear = _compiled.schedule_arrays(sch)
        ctxs.append((times, left, right, linear, MODE_CODES[sch.mode]))
    edge_rows = [segment_edges(s, duration) for s in schedules]
    ts_rows = [sample_times(duration, output_dt, e) for e in edge_rows]
    x0 = m.initial_state(run.initial, run.terrain, vehicle)
    nx = x0.shape[0]
    ends = np.empty((n, nx))
    status = np.zeros(n, dtype=np.int64)
    evals = np.zeros(n)
    reached = np.zeros(n)
    mt = max(len(r) for r in ts_rows)
    traj = np.empty((n, mt, nx)) if trajectories else None
    cap = evaluation_cap(duration, max_evaluations, m)
    off_map = getattr(m, "off_map", None)  # body3d: a run must stay on a heightmap
    left = np.full(n, "", dtype=object)

    def run_one(i):
        si = min(i, len(schedules) - 1)
        ts = ts_rows[si]
        out = np.empty((len(ts), nx))
        stats = np.zeros(_integrate.N_STATS)
        st = _compiled.run_kernel(m, method, (*ctxs[si], rows[i]), x0, edge_rows[si], ts, out,
                                  stats, rtol=rtol, atol=atol, cap=cap, dt=dt)
        if method == "RK4" and st == _integrate.OK and stats[_integrate.ERR_RATIO] > 1.0:
            st = STEP_TOO_LARGE
        ends[i] = out[-1]
        status[i] = st
        if off_map is not None and st == _integrate.OK:
            left[i] = off_map(ts, out, run.terrain, vehicle) or ""
        evals[i] = stats[_integrate.EVALS]
        reached[i] = stats[_integrate.T_REACHED]
        if trajectories:
            traj[i, :len(ts)] = out

    run_all(n, run_one, threads() if parallel else 1, progress, progress_every)
    names, reasons = _run_status(status, reached, evals, cap, duration, left)
    bad = names != "ok"
    ends[bad] = np.nan
    if trajectories:
        traj[bad] = np.nan
    # plane coordinates and heading by the model's own geometry (body3d's states are not
    # x, y, yaw), one run at a time (a heading is unwrapped along a run, not across runs)
    xy0 = m.geometry(x0[None, :], run.terrain, vehicle)[0][0]
    geo = [m.geometry(e[None, :], run.terrain, vehicle)[:2] for e in ends]
    xy = np.array([g[0][0] for g in geo]).reshape(n, 2)
    d = np.hypot(xy[:, 0] - xy0[0], xy[:, 1] - xy0[1])
    same_grid = len(modes) == 1 and len({len(r) for r in ts_rows}) == 1
    return BatchResult(params=samples, end_states=ends, state_names=m.state_names, distance=d,
                       heading=np.array([g[1][0] for g in geo], dtype=float),
                       t=ts_rows[0] if trajectories and same_grid else None,
                       states=traj if trajectories else None, evaluations=evals,
                       method=method, status=names, reasons=reasons)


def _run_status(codes, reached, evals, cap, duration, left=None):
    """Each run's :data:`RUN_STATUS` name and reason from its kernel status code; a run with
    a reason in ``left`` (it left the terrain map: :func:`skidsteer.models.body3d.off_map`)
    failed, whatever its code."""
    names = np.full(codes.size, "ok", dtype=object)
    reasons = np.full(codes.size, "", dtype=object)
    for i in np.flatnonzero(left != "") if left is not None else ():
        names[i], reasons[i] = "failed", left[i]
    for i in np.flatnonzero(codes != _integrate.OK):
        at = f"at t = {reached[i]:.6g} s of {duration:g} s"
        if codes[i] == _integrate.STALLED:
            names[i] = "stalled"
            reasons[i] = f"{int(evals[i])} evaluations (cap {cap}) {at}"
        elif codes[i] == STEP_TOO_LARGE:
            names[i] = "failed"
            reasons[i] = "step too large for the tolerances (RK4 guard): lower dt or use RK45"
        else:
            names[i] = "failed"
            reasons[i] = f"{_integrate.STATUS_NAMES[codes[i]]} {at}"
    return names.astype(str), reasons.astype(str)
