"""Compiled single runs of the Coulomb model: the same :func:`skidsteer.model.rhs`, jitted.

Nothing here restates the physics. :func:`jit` compiles a plain-Python function with
``numba.njit`` after rebinding the model functions it calls (:func:`skidsteer.model.rhs` and
its helpers :func:`~skidsteer.friction.smooth_sign`, :func:`~skidsteer.loads.wheel_loads`,
:func:`~skidsteer.loads.clip_liftoff`, :func:`~skidsteer.drive.envelope_clip`) to their
compiled versions, so the kernel is the reference model's own code. The integrators are
compiled too, so no Python runs per step:

* ``"RK45"``: Dormand–Prince 5(4) with scipy's ``RK45`` error control step for step (same
  tableau, RMS error norm with ``atol + rtol·max(|y|, |y_new|)``, safety 0.9, step factor in
  [0.2, 10], the same initial step selection and the same 4th-order dense output for the
  samples), segment by segment at the schedule's breakpoints as
  :func:`skidsteer.simulate.simulate` does;
* ``"RK4"``: classic fixed-step RK4 with steps of at most ``dt`` landing on the output grid,
  the rule of :func:`skidsteer.simulate.simulate`'s ``method="RK4"``.

numba is an optional extra (``pip install "skidsteer[fast]"``); without it
:func:`simulate_fast` raises :class:`ImportError`. Compiled code is cached on disk
(``cache=True``); the cache key includes a digest of the model's source files, so editing a
helper in another module (which numba's own cache would not notice) recompiles.
"""

from __future__ import annotations

import functools
import hashlib
import itertools
import math
import types
from pathlib import Path

import numpy as np

from . import drive as _drive
from . import friction as _friction
from . import loads as _loads
from . import model as _model
from .drive import PiecewiseTorque, SampledTorque
from .model import CoulombOptions, CoulombParams, rhs
from .scenarios import InitialState, Scenario, prepare_run
from .simulate import MODELS, SimulationError, liftoff_intervals, time_grid
from .terrain import Plane
from .trajectory import Trajectory
from .vehicle import ParameterError, Vehicle

_MODEL_FUNCS = (
    (_friction, "smooth_sign"), (_drive, "envelope_clip"), (_loads, "wheel_loads"),
    (_loads, "clip_liftoff"), (_model, "_split_side"), (_model, "_slip_factors"),
    (_model, "_sliding_forces"), (_model, "_solve_stick"), (_model, "_stick_forces"),
    (_model, "_outputs"), (_model, "rhs"),
)
"""Model functions compiled, callees first."""

_SOURCES = ("friction.py", "drive.py", "loads.py", "model.py", "fast.py", "batch.py")

# scipy.integrate.RK45's Dormand–Prince tableau, error weights and dense-output matrix
_C = (0.0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1.0)
_A = np.array([
    [0, 0, 0, 0, 0],
    [1 / 5, 0, 0, 0, 0],
    [3 / 40, 9 / 40, 0, 0, 0],
    [44 / 45, -56 / 15, 32 / 9, 0, 0],
    [19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729, 0],
    [9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656]])
_B = np.array([35 / 384, 0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84])
_E = np.array([-71 / 57600, 0, 71 / 16695, -71 / 1920, 17253 / 339200, -22 / 525, 1 / 40])
_P = np.array([
    [1, -8048581381 / 2820520608, 8663915743 / 2820520608, -12715105075 / 11282082432],
    [0, 0, 0, 0],
    [0, 131558114200 / 32700410799, -68118460800 / 10900136933, 87487479700 / 32700410799],
    [0, -1754552775 / 470086768, 14199869525 / 1410260304, -10690763975 / 1880347072],
    [0, 127303824393 / 49829197408, -318862633887 / 49829197408,
     701980252875 / 199316789632],
    [0, -282668133 / 205662961, 2019193451 / 616988883, -1453857185 / 822651844],
    [0, 40617522 / 29380423, -110615467 / 29380423, 69997945 / 29380423]])

OK, STALLED, NON_FINITE, TOO_SMALL = 0, 1, 2, 3
"""Kernel status codes."""


def _numba():
    try:
        import numba
    except ImportError as e:
        raise ImportError("the compiled path (skidsteer.fast, skidsteer.batch) needs numba: "
                          "pip install 'skidsteer[fast]'") from e
    return numba


@functools.cache
def _digest() -> str:
    here = Path(__file__).parent
    h = hashlib.sha256()
    for name in _SOURCES:
        if (here / name).is_file():
            h.update((here / name).read_bytes())
    return h.hexdigest()[:12]


_compiled: dict[str, object] = {}


def jit(fn, parallel: bool = False):
    """``numba.njit`` of ``fn`` with the model functions it calls rebound to compiled ones.

    Parameters
    ----------
    fn : a plain-Python function whose globals name model functions or earlier :func:`jit`
        results (looked up by name).
    parallel : compile with ``parallel=True`` (``numba.prange`` loops run on all cores).

    Returns
    -------
    The compiled dispatcher, also registered under ``fn.__name__`` for later :func:`jit` calls.
    """
    nb = _numba()
    if not _compiled:
        _compiled["prange"] = nb.prange
        for module, name in _MODEL_FUNCS:
            _compiled[name] = _clone_and_jit(nb, getattr(module, name), False)
    return _clone_and_jit(nb, fn, parallel)


def _clone_and_jit(nb, fn, parallel):
    g = dict(fn.__globals__)
    g.update(_compiled)
    clone = types.FunctionType(fn.__code__, g, fn.__name__, fn.__defaults__, fn.__closure__)
    clone.__module__ = fn.__module__
    # the disk cache's key: source digest, and the parallel flag (one cache entry each)
    clone.__qualname__ = f"{fn.__qualname__}_{_digest()}{'_par' if parallel else ''}"
    out = nb.njit(cache=True, parallel=parallel, nogil=True)(clone)
    if not parallel:
        _compiled[fn.__name__] = out
    return out


def flat_params(p: CoulombParams) -> CoulombParams:
    """``p`` with float fields as floats (one compiled signature whatever the inputs)."""
    return CoulombParams(*(float(v) for v in p[:-1]), int(p.n_iter))


# ---- kernels (compiled by jit(); plain Python otherwise) -----------------------------------

def command_at(t, times, left, right, linear):
    """Commanded side torques at ``t``: piecewise constant (``times[k] ≤ t``) or linear."""
    n = times.shape[0]
    if linear:
        if t <= times[0]:
            return left[0], right[0]
        if t >= times[n - 1]:
            return left[n - 1], right[n - 1]
        k = 0
        while times[k + 1] <= t:
            k += 1
        f = (t - times[k]) / (times[k + 1] - times[k])
        return left[k] + f * (left[k + 1] - left[k]), right[k] + f * (right[k + 1] - right[k])
    k = 0
    while k + 1 < n and times[k + 1] <= t:
        k += 1
    return left[k], right[k]


def derivative(t, y, out, times, left, right, linear, locked, p):
    """Write ``ẏ`` of the model into ``out``; False when a component is not finite."""
    cl, cr = command_at(t, times, left, right, linear)
    xd = rhs(y[2], y[3], y[4], y[5], cl, cr, locked, p)[0]
    ok = True
    for i in range(6):
        out[i] = xd[i]
        if not math.isfinite(xd[i]):
            ok = False
    return ok


def rms(v, scale):
    """RMS norm of ``v / scale`` (scipy's ``norm``)."""
    s = 0.0
    for i in range(v.shape[0]):
        s += (v[i] / scale[i]) ** 2
    return math.sqrt(s / v.shape[0])


def dp45_segment(t0, t1, y0, grid, rtol, atol, times, left, right, linear, locked, p,
                 max_evals, evals, out):
    """Dormand–Prince 5(4) from ``t0`` to ``t1`` as scipy's RK45; samples at ``grid[1:]``.

    Returns ``(status, t, evals)``: status code, time reached, evaluations so far (counting
    ``evals`` given). Samples are written to ``out[:len(grid) - 1]``.
    """
    n = 6
    y = y0.copy()
    f = np.empty(n)
    k = np.empty((7, n))
    ytmp = np.empty(n)
    scale = np.empty(n)
    t = t0
    evals += 1
    if not derivative(t, y, f, times, left, right, linear, locked, p):
        return NON_FINITE, t, evals
    # initial step (scipy.integrate._ivp.common.select_initial_step, order 4)
    interval = abs(t1 - t0)
    for i in range(n):
        scale[i] = atol + abs(y[i]) * rtol
    d0, d1 = rms(y, scale), rms(f, scale)
    h0 = 1e-6 if (d0 < 1e-5 or d1 < 1e-5) else 0.01 * d0 / d1
    h0 = min(h0, interval)
    for i in range(n):
        ytmp[i] = y[i] + h0 * f[i]
    evals += 1
    if not derivative(t0 + h0, ytmp, k[1], times, left, right, linear, locked, p):
        return NON_FINITE, t0 + h0, evals
    for i in range(n):
        k[1, i] -= f[i]
    d2 = rms(k[1], scale) / h0
    if d1 <= 1e-15 and d2 <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** (1 / 5)
    h_abs = min(100 * h0, h1, interval)
    y_new = np.empty(n)
    err = np.empty(n)
    j = 1  # next grid sample
    while t < t1:
        min_step = 10 * abs(np.nextafter(t, np.inf) - t)
        h_abs = max(h_abs, min_step)
        rejected = False
        while True:
            if h_abs < min_step:
                return TOO_SMALL, t, evals
            t_new = t + h_abs
            if t_new - t1 > 0:
                t_new = t1
            h = t_new - t
            h_abs = abs(h)
            k[0] = f
            for s in range(1, 6):
                for i in range(n):
                    acc = 0.0
                    for q in range(s):
                        acc += k[q, i] * _A[s, q]
                    ytmp[i] = y[i] + acc * h
                if evals >= max_evals:
                    return STALLED, t, evals
                evals += 1
                if not derivative(t + _C[s] * h, ytmp, k[s], times, left, right, linear,
                                  locked, p):
                    return NON_FINITE, t + _C[s] * h, evals
            for i in range(n):
                acc = 0.0
                for q in range(6):
                    acc += k[q, i] * _B[q]
                y_new[i] = y[i] + h * acc
            if evals >= max_evals:
                return STALLED, t, evals
            evals += 1
            if not derivative(t + h, y_new, k[6], times, left, right, linear, locked, p):
                return NON_FINITE, t + h, evals
            for i in range(n):
                scale[i] = atol + max(abs(y[i]), abs(y_new[i])) * rtol
                acc = 0.0
                for q in range(7):
                    acc += k[q, i] * _E[q]
                err[i] = acc * h
            error_norm = rms(err, scale)
            if error_norm < 1:
                if error_norm == 0:
                    factor = 10.0
                else:
                    factor = min(10.0, 0.9 * error_norm ** -0.2)
                if rejected:
                    factor = min(1.0, factor)
                h_abs *= factor
                break
            h_abs *= max(0.2, 0.9 * error_norm ** -0.2)
            rejected = True
        # dense output at the grid samples in (t, t_new]
        while j < grid.shape[0] and grid[j] <= t_new:
            x = (grid[j] - t) / h
            for i in range(n):
                acc = 0.0
                for q in range(7):
                    acc += k[q, i] * (_P[q, 0] * x + _P[q, 1] * x * x + _P[q, 2] * x ** 3
                                      + _P[q, 3] * x ** 4)
                out[j - 1, i] = y[i] + h * acc
            j += 1
        t = t_new
        y[:] = y_new
        f[:] = k[6]
    return OK, t, evals


def rk4_path(y0, tgrid, store, restart, dt, times, left, right, linear, locked, p, out):
    """Fixed-step RK4 through the times ``tgrid`` (steps of at most ``dt`` landing on each).

    The state at ``tgrid[j]`` is written to the next row of ``out`` where ``store[j]``;
    where ``restart[j]`` (a schedule switch) the time restarts exactly at ``tgrid[j]``.
    Returns ``(status, end state)``.
    """
    n = 6
    y = y0.copy()
    k1, k2, k3, k4 = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    ytmp = np.empty(n)
    t = tgrid[0]
    row = 0
    if store[0]:
        out[0] = y
        row = 1
    for j in range(1, tgrid.shape[0]):
        tg = tgrid[j]
        m = max(1, math.ceil((tg - t) / dt - 1e-9))
        h = (tg - t) / m
        for _ in range(m):
            ok = derivative(t, y, k1, times, left, right, linear, locked, p)
            for i in range(n):
                ytmp[i] = y[i] + h / 2 * k1[i]
            ok &= derivative(t + h / 2, ytmp, k2, times, left, right, linear, locked, p)
            for i in range(n):
                ytmp[i] = y[i] + h / 2 * k2[i]
            ok &= derivative(t + h / 2, ytmp, k3, times, left, right, linear, locked, p)
            for i in range(n):
                ytmp[i] = y[i] + h * k3[i]
            ok &= derivative(t + h, ytmp, k4, times, left, right, linear, locked, p)
            if not ok:
                return NON_FINITE, y
            for i in range(n):
                y[i] = y[i] + h / 6 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i])
            t = t + h
        if restart[j]:
            t = tg  # a segment starts here, as simulate() restarts its RK4 at each switch
        if store[j]:
            out[row] = y
            row += 1
    return OK, y


def outputs_along(states, cmds, locked, p, out):
    """Model outputs (:data:`skidsteer.model.OUTPUT_NAMES`) at every sample into ``out``."""
    for j in range(states.shape[0]):
        s = states[j]
        o = rhs(s[2], s[3], s[4], s[5], cmds[j, 0], cmds[j, 1], locked, p)[1]
        for i in range(16):
            out[j, i] = o[i]


@functools.cache
def kernels() -> types.SimpleNamespace:
    """The compiled kernels (compiled or loaded from the disk cache on first use)."""
    ns = types.SimpleNamespace()
    for fn in (command_at, derivative, rms, dp45_segment, rk4_path, outputs_along):
        setattr(ns, fn.__name__, jit(fn))
    return ns


def schedule_arrays(inputs) -> tuple[np.ndarray, np.ndarray, np.ndarray, bool]:
    """``(times, left, right, linear)`` of a torque schedule or :class:`~skidsteer.drive.Hold`.

    Raises
    ------
    ParameterError
        For schedules the compiled path cannot represent (speed modes).
    """
    if inputs.mode == "hold":
        return np.zeros(1), np.zeros(1), np.zeros(1), False
    if inputs.mode != "torque":
        raise ParameterError(f"inputs: {inputs.describe()!r} (mode {inputs.mode!r}): the "
                             "compiled Coulomb path takes torque schedules or hold")
    if isinstance(inputs, (PiecewiseTorque, SampledTorque)):
        return (np.asarray(inputs.times, float), np.asarray(inputs.left, float),
                np.asarray(inputs.right, float), isinstance(inputs, SampledTorque))
    left, right = inputs(0.0)
    return np.zeros(1), np.array([float(left)]), np.array([float(right)]), False


def segment_grids(inputs, duration: float, output_dt: float) -> list[np.ndarray]:
    """Output grids of the segments between the schedule's breakpoints (as ``simulate``)."""
    edges = [0.0] + [b for b in inputs.breakpoints if 0 < b < duration] + [duration]
    return [time_grid(a, b, output_dt) for a, b in itertools.pairwise(edges)]


def simulate_fast(vehicle: Vehicle | None = None, scenario: Scenario | str | None = None, *,
                  inputs=None, terrain: Plane | None = None, duration: float | None = None,
                  initial: InitialState | None = None, method: str = "RK45",
                  rtol: float = 1e-6, atol: float = 1e-9, dt: float = 1e-3,
                  output_dt: float = 0.01, options: CoulombOptions | None = None,
                  max_evaluations: int = 100_000) -> Trajectory:
    """The Coulomb model's :func:`~skidsteer.simulate.simulate`, compiled end to end.

    Parameters are those of :func:`skidsteer.simulate.simulate` for ``model="coulomb"``
    (its defaults too); ``method`` is ``"RK45"`` (scipy's RK45, compiled) or ``"RK4"``.
    Lift-off is reported as events; the run does not stop on it.

    Returns
    -------
    Trajectory
        As :func:`~skidsteer.simulate.simulate` builds it, with
        ``settings["kernel"] = "numba"``.

    Raises
    ------
    ImportError
        Without numba. ParameterError: bad input. SimulationError: as ``simulate``.
    """
    k = kernels()
    run = prepare_run(vehicle, scenario, inputs, terrain, duration, initial)
    vehicle, sc, inputs, terrain = run.vehicle, run.scenario, run.inputs, run.terrain
    duration, initial = run.duration, run.initial
    for name, val in (("output_dt", output_dt), ("dt", dt)):
        if not (isinstance(val, (int, float)) and math.isfinite(val) and val > 0):
            raise ParameterError(f"{name} = {val!r} s: must be positive and finite")
    if method not in ("RK45", "RK4"):
        raise ParameterError(f"method = {method!r}: the compiled path has 'RK45' and 'RK4'")
    m = MODELS["coulomb"]
    p = flat_params(m.params(vehicle, terrain, options))
    times, left, right, linear = schedule_arrays(inputs)
    locked = inputs.mode == "hold"
    x = m.x0(initial, terrain, vehicle)
    grids = segment_grids(inputs, duration, output_dt)
    evals = 0
    if method == "RK4":
        tgrid = np.concatenate([grids[0]] + [g[1:] for g in grids[1:]])
        states = np.empty((len(tgrid), 6))
        restart = np.isin(tgrid, [g[0] for g in grids])
        status, _ = k.rk4_path(x, tgrid, np.ones(len(tgrid), np.bool_), restart, float(dt),
                               times, left, right, linear, locked, p, states)
        evals = 4 * sum(max(1, math.ceil((b - a) / dt - 1e-9))
                        for a, b in itertools.pairwise(tgrid))
        if status != OK:
            raise SimulationError("non-finite derivative in the compiled RK4 run")
        t = tgrid
    else:
        ts, xs = [np.array([0.0])], [x[None, :]]
        for g in grids:
            seg = np.empty((len(g) - 1, 6))
            status, te, evals = k.dp45_segment(g[0], g[-1], x, g, float(rtol), float(atol),
                                               times, left, right, linear, locked, p,
                                               max_evaluations, evals, seg)
            _raise_for(status, te, duration, max_evaluations)
            ts.append(g[1:])
            xs.append(seg)
            x = seg[-1]
        t, states = np.concatenate(ts), np.vstack(xs)
        keep = np.concatenate([[True], np.diff(t) > 0])
        t, states = t[keep], states[keep]
    if not np.all(np.isfinite(states)):
        raise SimulationError("non-finite state in the solution")
    cmds = np.array([inputs(ti) for ti in t], dtype=float).reshape(-1, 2)
    outs = np.empty((len(t), len(_model.OUTPUT_NAMES)))
    k.outputs_along(states, cmds, locked, p, outs)
    outputs = {n: outs[:, i] for i, n in enumerate(_model.OUTPUT_NAMES)}
    xy, heading, pose, velocity = m.geometry(states, terrain, vehicle)
    return Trajectory(
        t=t, states=states, state_names=m.state_names, state_units=m.state_units,
        inputs=cmds, outputs=outputs, pose=pose, plane_xy=xy, heading=heading,
        velocity=velocity, vehicle=vehicle, terrain=terrain, model="coulomb",
        scenario=sc.name if sc else None, events=liftoff_intervals(t, outputs),
        settings={"method": method, "rtol": rtol, "atol": atol, "dt": dt,
                  "output_dt": output_dt, "evaluations": evals,
                  "options": options or CoulombOptions(), "inputs": inputs.describe(),
                  "kernel": "numba"})


def _raise_for(status: int, t: float, duration: float, max_evaluations: int) -> None:
    if status == STALLED:
        raise SimulationError(
            f"solver stalled: {max_evaluations} right-hand-side evaluations reached at "
            f"t = {t:.6g} s of {duration:g} s (step size collapsed)")
    if status == NON_FINITE:
        raise SimulationError(f"non-finite derivative at t = {t:.6g} s")
    if status == TOO_SMALL:
        raise SimulationError(f"solver failed at t = {t:.6g} s: step size too small")
