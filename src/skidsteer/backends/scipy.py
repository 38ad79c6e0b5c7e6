"""The reference backend: a model's pure-Python ``rhs`` through scipy's ``solve_ivp``.

Methods: any ``solve_ivp`` method (``"RK45"``, Dormand–Prince 5(4), is MATLAB ode45's pair;
``"DOP853"``, ``"LSODA"``, ``"Radau"``, ``"BDF"``), or ``"RK4"``: classic fixed-step RK4 with
steps of at most ``dt`` landing on the output grid, under the accuracy guard of
:func:`skidsteer.integrate.rk4` (a step too large for ``rtol``/``atol`` is refused with the
largest step the error estimate accepts, never returned silently wrong), or ``"ode45"``: the
Dormand–Prince pair under GNU Octave's ode45 rules (:func:`skidsteer.integrate.ode45`, plain
Python; the thesis listing's default). Piecewise inputs are
integrated segment by segment so that no step straddles a switch. Events: lift-off (terminal
when ``stop_on_liftoff``) and a user ``stop(t, named_state)`` falling through zero (adaptive
methods only).
"""

from __future__ import annotations

import itertools
import math
import warnings

import numpy as np
from scipy.integrate import solve_ivp

from ..physics.contact import MODE_CODES
from ..trajectory import Event
from ..vehicle import ParameterError
from . import STIFF_METHODS, SimulationError, evaluation_cap
from .common import build_trajectory, sample_times, segment_edges


def run_model(model, run, params, *, method, rtol, atol, dt, output_dt, stop_on_liftoff,
              stop, max_evaluations, options):
    """Integrate ``model`` over the prepared ``run`` (:func:`skidsteer.scenarios.prepare_run`)."""
    inputs, duration = run.inputs, run.duration
    mode = MODE_CODES[inputs.mode]
    names = model.state_names
    cap = evaluation_cap(duration, max_evaluations, model)
    evals = [0]
    f = model.rhs

    def rhs(t, x):
        evals[0] += 1
        if evals[0] > cap:
            hint = ("raise max_evaluations" if method in STIFF_METHODS else
                    "raise max_evaluations, or use a stiff method such as 'LSODA' or 'Radau'")
            raise SimulationError(
                f"solver stalled: {cap} right-hand-side evaluations reached at t = {t:.6g} s "
                f"of {duration:g} s ({hint})")
        c = inputs(t)
        xdot = f(x.tolist(), float(c[0]), float(c[1]), mode, params)[0]
        if not all(math.isfinite(v) for v in xdot):
            bad = [n for n, v in zip(names, xdot) if not math.isfinite(v)]
            raise SimulationError(f"non-finite derivative of {bad} at t = {t:.6g} s")
        return xdot

    def outputs_at(t, x):
        c = inputs(t)
        return f(list(map(float, x)), float(c[0]), float(c[1]), mode, params)[1]

    def ev_liftoff(t, x):
        return model.liftoff(outputs_at(t, x))

    ev_liftoff.terminal, ev_liftoff.direction = True, -1

    def ev_stop(t, x):
        return float(stop(t, dict(zip(names, map(float, x)))))

    ev_stop.terminal, ev_stop.direction = True, -1
    events = ([ev_liftoff] if stop_on_liftoff else []) + ([ev_stop] if stop else [])

    x0 = model.initial_state(run.initial, run.terrain, run.vehicle)
    log = []
    ts, xs = [np.array([0.0])], [x0[None, :]]
    if stop_on_liftoff and ev_liftoff(0.0, x0) <= 0:
        log.append(Event("liftoff", 0.0, "a wheel's normal load is zero at the start"))
    else:
        edges = segment_edges(inputs, duration)
        x = x0
        own = method.upper() == "RK4" or method == "ode45"
        if own:
            if events:
                raise ParameterError(f"method = {method!r}: stop and stop_on_liftoff need a "
                                     "solve_ivp method (lift-off is still reported as events)")
            seg_t, seg_x = _own(rhs, edges, x, method, dt, rtol, atol, output_dt, cap)
            ts.append(seg_t)
            xs.append(seg_x)
        # one output grid for the run, the compiled backend's (sample_times), cut at the
        # switches: each segment samples the grid points inside it and its two ends
        ts_all = sample_times(duration, output_dt, edges)
        for t0, t1 in ([] if own else itertools.pairwise(edges)):
            grid = ts_all[(ts_all >= t0) & (ts_all <= t1)]
            seg_t, seg_x, hit = _adaptive(rhs, events, t0, t1, x, method, rtol, atol, grid)
            ts.append(seg_t)
            xs.append(seg_x)
            x = seg_x[-1]
            if hit is not None:
                which, te = hit
                kind = "liftoff" if events[which] is ev_liftoff else "stop"
                detail = ("a wheel's normal load reached zero" if kind == "liftoff"
                          else "stop condition met")
                log.append(Event(kind, te, detail))
                break
    t = np.concatenate(ts)
    states = np.vstack(xs)
    keep = np.concatenate([[True], np.diff(t) > 0])
    t, states = t[keep], states[keep]
    cmds = np.array([inputs(ti) for ti in t], dtype=float)
    outs = np.array([outputs_at(ti, xi) for ti, xi in zip(t, states)])
    settings = {"backend": "scipy", "method": method, "rtol": rtol, "atol": atol, "dt": dt,
                "output_dt": output_dt, "evaluations": evals[0], "options": options,
                "inputs": inputs.describe()}
    return build_trajectory(model, run, t, states, cmds, outs, log, settings)


def _adaptive(rhs, events, t0, t1, x0, method, rtol, atol, grid):
    """One segment ``[t0, t1]`` sampled at ``grid`` (from ``t0`` to ``t1``); the samples
    after the first, and the event hit ``(index, time)`` if any."""
    with warnings.catch_warnings(record=True) as caught:  # LSODA's warnings: in the error
        warnings.simplefilter("always")
        try:
            sol = solve_ivp(rhs, (t0, t1), x0, method=method, rtol=rtol, atol=atol,
                            t_eval=grid, events=events or None)
        except ValueError as e:
            raise ParameterError(f"method = {method!r}: {e}") from None
    if sol.status == -1:
        said = "; ".join(dict.fromkeys(str(w.message).strip() for w in caught))
        raise SimulationError(f"solver failed at t = {sol.t[-1] if len(sol.t) else t0:.6g} s: "
                              f"{sol.message}" + (f" ({said})" if said else ""))
    t, y = sol.t[1:], sol.y.T[1:]
    hit = None
    if sol.status == 1:
        for i, te in enumerate(sol.t_events):
            if len(te):
                hit = (i, float(te[0]))
                t = np.append(t, te[0])
                y = np.vstack([y, sol.y_events[i][0]])
                break
    return t, y, hit


def _own(rhs, edges, x0, method, dt, rtol, atol, output_dt, cap):
    """Guarded fixed-step RK4 (:func:`skidsteer.integrate.rk4`) or Octave's ode45
    (:func:`skidsteer.integrate.ode45`), plain Python, over the output grid and the
    schedule's switch times; the samples after the first."""
    from .. import integrate as _integrate

    duration = float(edges[-1])
    ts = sample_times(duration, output_dt, edges)

    def deriv(t, y, out, ctx):
        xd = rhs(t, y)
        out[:] = xd
        return True

    try:
        if method == "ode45":
            sol = _integrate.integrate(deriv, (), np.asarray(x0, float), ts, edges=edges,
                                       method="ode45", rtol=rtol, atol=atol, max_evals=cap + 1)
        else:
            sol = _integrate.integrate(deriv, (), np.asarray(x0, float), ts, edges=edges,
                                       method="rk4", h=float(dt), rtol=rtol, atol=atol)
    except _integrate.StepTooLarge as e:
        raise SimulationError(
            f"dt = {dt:g} s is too large for rtol = {rtol:g}, atol = {atol:g}: estimated local "
            f"error {e.error_ratio:.3g} times the tolerance; use dt <= {e.max_step:.3g} s or an "
            "adaptive method") from None
    except _integrate.IntegrationError as e:
        raise SimulationError(str(e)) from None
    return sol.t[1:], sol.y[1:]
