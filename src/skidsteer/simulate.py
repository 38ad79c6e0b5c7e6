"""simulate(): integrate a model over a scenario; adaptive Runge–Kutta or fixed-step RK4.

Models (:data:`MODELS`):

* ``"coulomb"`` — the corrected chapter-3 model (:mod:`skidsteer.model`). Default tolerances
  ``rtol = 1e-6``, ``atol = 1e-9``.
* ``"thesis-listing"`` — the appendix listing as printed (:mod:`skidsteer.listing`), run by
  default with ode45's own tolerances ``rtol = 1e-3``, ``atol = 1e-6``.
* ``"slip"`` — wheel spin as state, traction from slip through the vehicle's friction law
  and DC motor model (:mod:`skidsteer.slip`); takes torque, hold, prescribed-speed and PI
  speed-control inputs. Default tolerances as ``"coulomb"``.

Methods: any ``scipy.integrate.solve_ivp`` method (``"RK45"``, Dormand–Prince 5(4), is MATLAB
ode45's pair and the default of the thesis models; ``"DOP853"``; ``"LSODA"``, the slip model's
default), or ``"RK4"``: classic fixed-step
fourth-order Runge–Kutta with step ``dt``. Piecewise inputs are integrated segment by segment
so that no step straddles a switch.

Events: lift-off (a wheel's normal load reaches zero: the body would pitch or roll, which the
planar model cannot follow) ends the run when ``stop_on_liftoff``, and is otherwise reported as
intervals in ``Trajectory.events``; ``stop(t, state) -> float`` ends the run when its value
falls through zero. Solver failure, a non-finite state or derivative, and a stalled solver
(``max_evaluations`` right-hand-side calls) raise :class:`SimulationError`.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.integrate import solve_ivp

from . import listing as _listing
from . import model as _model
from . import slip as _slip
from .frames import rot_z_batch, rpy_from_matrix
from .scenarios import InitialState, Scenario, positive_seconds, prepare_run
from .terrain import Plane
from .trajectory import Event, Trajectory
from .vehicle import ParameterError, Vehicle


class SimulationError(RuntimeError):
    """The integration failed: solver error, non-finite values, or a stalled solver."""


def _plane_pose(terrain: Plane, xy: np.ndarray, heading: np.ndarray, h: float):
    """World pose (N, 6) of a CG at plane coordinates ``xy``, height ``h``, heading (rad)."""
    r_wp = terrain.rotation()
    local = np.column_stack([xy, np.full(len(xy), h)])
    pos = local @ r_wp.T
    r_wb = r_wp @ rot_z_batch(heading)
    return np.column_stack([pos, rpy_from_matrix(r_wb)])


@dataclass(frozen=True)
class _Coulomb:
    name = "coulomb"
    state_names = _model.STATE_NAMES
    state_units = _model.STATE_UNITS
    output_names = _model.OUTPUT_NAMES
    tolerances = (1e-6, 1e-9)
    method = "RK45"

    def params(self, vehicle, terrain, options):
        return _model.make_params(vehicle, terrain, options)

    def x0(self, init: InitialState, terrain, vehicle):
        return np.array([init.x, init.y, init.heading, init.vx, init.vy, init.yaw_rate])

    modes = ("torque", "hold")

    def evaluate(self, x, cmd, mode, p):
        return _model.evaluate(x, cmd, mode == "hold", p)

    def liftoff(self, out) -> float:
        return out[-1]

    def geometry(self, states, terrain, vehicle):
        xy, heading = states[:, :2], states[:, 2]
        pose = _plane_pose(terrain, xy, heading, vehicle.geometry.cg_height)
        return xy, heading, pose, states[:, 3:6]


@dataclass(frozen=True)
class _Listing:
    name = "thesis-listing"
    state_names = _listing.STATE_NAMES
    state_units = _listing.STATE_UNITS
    output_names = _listing.OUTPUT_NAMES
    tolerances = (1e-3, 1e-6)
    method = "RK45"

    def params(self, vehicle, terrain, options):
        if options is not None:
            raise ParameterError("options: the thesis-listing model takes no options")
        return _listing.make_params(vehicle)

    def x0(self, init: InitialState, terrain, vehicle):
        # Initial attitude and position from the plane, converted to the listing's SAE axes.
        pose = _plane_pose(terrain, np.array([[init.x, init.y]]), np.array([init.heading]),
                           vehicle.geometry.cg_height)[0]
        x = np.zeros(12)
        x[2], x[3], x[4] = -init.yaw_rate, init.vx, -init.vy
        x[6:9] = pose[0], -pose[1], -pose[2]
        x[9:12] = np.degrees([pose[3], -pose[4], -pose[5]])
        return x

    modes = ("torque",)

    def evaluate(self, x, cmd, mode, p):
        return _listing.diffa1a12(x, cmd[0], cmd[1], p)

    def liftoff(self, out) -> float:
        return 1.0  # the listing has no lift-off test

    def geometry(self, states, terrain, vehicle):
        pos = np.column_stack([states[:, 6], -states[:, 7], -states[:, 8]])
        rpy = np.radians(np.column_stack([states[:, 9], -states[:, 10], -states[:, 11]]))
        pose = np.column_stack([pos, rpy])
        r_wp = terrain.rotation()
        xy = (pos @ r_wp)[:, :2]
        # in-plane heading: direction of body x in plane axes
        yaw, pitch = rpy[:, 2], rpy[:, 1]
        bx = np.column_stack([np.cos(yaw) * np.cos(pitch), np.sin(yaw) * np.cos(pitch),
                              -np.sin(pitch)]) @ r_wp
        velocity = np.column_stack([states[:, 3], -states[:, 4], -states[:, 2]])  # SAE -> REP-103
        return xy, np.arctan2(bx[:, 1], bx[:, 0]), pose, velocity


@dataclass(frozen=True)
class _Slip:
    name = "slip"
    state_names = _slip.STATE_NAMES
    state_units = _slip.STATE_UNITS
    output_names = _slip.OUTPUT_NAMES
    tolerances = (1e-6, 1e-9)
    method = "LSODA"
    modes = ("torque", "hold", "speed", "pid")

    def params(self, vehicle, terrain, options):
        if options is not None:
            raise ParameterError("options: the slip model's settings live in the vehicle's "
                                 "[contact] table")
        return _slip.make_params(vehicle, terrain)

    def x0(self, init: InitialState, terrain, vehicle):
        # wheels start rolling without slip at the initial velocity
        ht, r = vehicle.geometry.track / 2, vehicle.geometry.wheel_radius
        return np.array([init.x, init.y, init.heading, init.vx, init.vy, init.yaw_rate,
                         (init.vx - init.yaw_rate * ht) / r, (init.vx + init.yaw_rate * ht) / r,
                         0.0, 0.0])

    def evaluate(self, x, cmd, mode, p):
        return _slip.evaluate(x, cmd, mode, p)

    def liftoff(self, out) -> float:
        return out[-1]

    def geometry(self, states, terrain, vehicle):
        return _Coulomb.geometry(self, states, terrain, vehicle)


MODELS: dict[str, Any] = {m.name: m for m in (_Coulomb(), _Listing(), _Slip())}


def time_grid(t0: float, t1: float, dt: float) -> np.ndarray:
    n = math.floor((t1 - t0) / dt + 1e-9)
    g = t0 + dt * np.arange(n + 1)
    if t1 - g[-1] > 1e-9 * max(1.0, t1):
        g = np.append(g, t1)
    return g


def simulate(vehicle: Vehicle | None = None, scenario: Scenario | str | None = None, *,
             inputs=None, terrain: Plane | None = None, duration: float | None = None,
             initial: InitialState | None = None, model: str = "coulomb",
             method: str | None = None, rtol: float | None = None, atol: float | None = None,
             dt: float = 1e-3, output_dt: float = 0.01, stop_on_liftoff: bool = False,
             stop: Callable[[float, dict[str, float]], float] | None = None,
             options: _model.CoulombOptions | None = None,
             max_evaluations: int = 100_000, backend: str = "analytic") -> Trajectory:
    """Simulate a vehicle over a scenario (or explicit inputs, terrain, duration).

    Parameters
    ----------
    vehicle : Vehicle, default the Pioneer 3-AT preset.
    scenario : Scenario or its registered name; its inputs, terrain, duration, initial state
        and drive overrides are used unless given explicitly below.
    inputs : a torque schedule (:mod:`skidsteer.drive`) mapping t (s) to side torques (N·m).
    terrain : :class:`~skidsteer.terrain.Plane` (default flat).
    duration : s. initial : :class:`~skidsteer.scenarios.InitialState`.
    model : ``"coulomb"`` or ``"thesis-listing"``.
    method : solve_ivp method name, or ``"RK4"`` (fixed step ``dt``, s). Default per model:
        ``"RK45"`` (ode45's pair) for ``coulomb`` and the listing; ``"LSODA"`` for ``slip``,
        whose wheel-spin mode is stiff while a slip is inside the smoothing band ``ε``
        (time constant ``J ε / (r² · 1.5 µ N)`` ≈ 0.2 ms): LSODA switches between Adams and
        BDF as the stiffness comes and goes, 75 times fewer evaluations than RK45 on the
        straight run for the same result to 1e-4 m.
    rtol, atol : adaptive tolerances (default per model, see module docstring).
    output_dt : spacing of the returned samples, s.
    stop_on_liftoff : end the run when a wheel's load reaches zero (tip-over onset). Otherwise
        the run goes on with the load handed to the wheels still down
        (:func:`skidsteer.loads.clip_liftoff`) and each interval with a wheel off the ground
        is listed in ``Trajectory.events``.
    stop : ``f(t, named_state) -> float``; the run ends when it falls through zero.
    options : :class:`~skidsteer.model.CoulombOptions` for the Coulomb model.
    max_evaluations : right-hand-side calls after which the solver counts as stalled.
    backend : ``"analytic"`` (the models above), ``"compiled"`` (the ``coulomb`` model and its
        integrator compiled with numba, :mod:`skidsteer.fast`; optional extra
        ``skidsteer[fast]``; same trajectories) or ``"mujoco"``, the multibody cross-check of
        :mod:`skidsteer.mujoco_backend` (optional extra ``skidsteer[mujoco]``), which takes
        the vehicle, scenario, inputs, terrain, duration, initial state and ``output_dt`` only.
    """
    if backend == "mujoco":
        given = {"model": model != "coulomb", "method": method is not None,
                 "rtol": rtol is not None, "atol": atol is not None,
                 "options": options is not None, "stop": stop is not None,
                 "stop_on_liftoff": stop_on_liftoff}
        bad = [k for k, v in given.items() if v]
        if bad:
            raise ParameterError(f"backend = 'mujoco': {bad[0]} applies to the analytic "
                                 "backend only")
        from .mujoco_backend import simulate_mujoco

        return simulate_mujoco(vehicle, scenario, inputs=inputs, terrain=terrain,
                               duration=duration, initial=initial, output_dt=output_dt)
    if backend == "compiled":
        if model != "coulomb" or stop is not None or stop_on_liftoff:
            raise ParameterError("backend = 'compiled': runs model 'coulomb' without stop "
                                 "conditions (lift-off is reported, not stopped on)")
        from .fast import simulate_fast

        return simulate_fast(vehicle, scenario, inputs=inputs, terrain=terrain,
                             duration=duration, initial=initial, method=method or "RK45",
                             rtol=1e-6 if rtol is None else rtol,
                             atol=1e-9 if atol is None else atol, dt=dt, output_dt=output_dt,
                             options=options, max_evaluations=max_evaluations)
    if backend != "analytic":
        raise ParameterError(
            f"backend = {backend!r}: must be 'analytic', 'compiled' or 'mujoco'")
    if model not in MODELS:
        raise ParameterError(f"model = {model!r}: must be one of {sorted(MODELS)}")
    m = MODELS[model]
    run = prepare_run(vehicle, scenario, inputs, terrain, duration, initial)
    vehicle, sc, inputs, terrain = run.vehicle, run.scenario, run.inputs, run.terrain
    duration, initial = run.duration, run.initial
    positive_seconds(output_dt, "output_dt")
    positive_seconds(dt, "dt")
    method = m.method if method is None else method
    rtol = m.tolerances[0] if rtol is None else rtol
    atol = m.tolerances[1] if atol is None else atol

    if inputs.mode not in m.modes:
        raise ParameterError(
            f"inputs: {inputs.describe()!r} (mode {inputs.mode!r}) is not available in model "
            f"{model!r}, which takes {list(m.modes)}; wheel speeds need the 'slip' model")
    params = m.params(vehicle, terrain, options)
    mode = inputs.mode
    names = m.state_names
    evals = [0]

    def rhs(t, x):
        evals[0] += 1
        if evals[0] > max_evaluations:
            raise SimulationError(
                f"solver stalled: {max_evaluations} right-hand-side evaluations reached at "
                f"t = {t:.6g} s of {duration:g} s (step size collapsed)")
        xdot = m.evaluate(x, inputs(t), mode, params)[0]
        if not all(math.isfinite(v) for v in xdot):
            bad = [n for n, v in zip(names, xdot) if not math.isfinite(v)]
            raise SimulationError(f"non-finite derivative of {bad} at t = {t:.6g} s")
        return xdot

    def ev_liftoff(t, x):
        return m.liftoff(m.evaluate(x, inputs(t), mode, params)[1])

    ev_liftoff.terminal, ev_liftoff.direction = True, -1

    def ev_stop(t, x):
        return float(stop(t, dict(zip(names, map(float, x)))))

    ev_stop.terminal, ev_stop.direction = True, -1
    events = ([ev_liftoff] if stop_on_liftoff else []) + ([ev_stop] if stop else [])

    x0 = m.x0(initial, terrain, vehicle)
    if stop_on_liftoff and ev_liftoff(0.0, x0) <= 0:
        edges_done = True  # lifted already at the start: the run ends before it begins
    else:
        edges_done = False
    edges = [0.0] + [b for b in inputs.breakpoints if 0 < b < duration] + [float(duration)]
    ts, xs, log = [np.array([0.0])], [x0[None, :]], []
    x = x0
    if edges_done:
        log.append(Event("liftoff", 0.0, "a wheel's normal load is zero at the start"))
    for t0, t1 in itertools.pairwise(edges):
        if edges_done:
            break
        if method.upper() == "RK4":
            seg_t, seg_x, hit = _rk4(rhs, events, t0, t1, x, dt, output_dt)
        else:
            seg_t, seg_x, hit = _adaptive(rhs, events, t0, t1, x, method, rtol, atol, output_dt)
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
    if not np.all(np.isfinite(states)):
        raise SimulationError("non-finite state in the solution")

    cmds = np.array([inputs(ti) for ti in t], dtype=float)
    outs = np.array([m.evaluate(xi, ci, mode, params)[1] for xi, ci in zip(states, cmds)])
    outputs = {n: outs[:, i] for i, n in enumerate(m.output_names)}
    if "min_load_ratio" in outputs and not log:
        log.extend(liftoff_intervals(t, outputs))
    xy, heading, pose, velocity = m.geometry(states, terrain, vehicle)
    return Trajectory(
        t=t, states=states, state_names=names, state_units=m.state_units, inputs=cmds,
        outputs=outputs, pose=pose, plane_xy=xy, heading=heading, velocity=velocity,
        vehicle=vehicle,
        terrain=terrain, model=model, scenario=sc.name if sc else None, events=log,
        settings={"method": method, "rtol": rtol, "atol": atol, "dt": dt,
                  "output_dt": output_dt, "evaluations": evals[0],
                  "options": options or (_model.CoulombOptions() if model == "coulomb" else None),
                  "inputs": inputs.describe()})


def liftoff_intervals(t: np.ndarray, outputs: dict[str, np.ndarray]) -> list[Event]:
    """Events for each sampled interval during which some wheel carried no load."""
    off = outputs["min_load_ratio"] <= 0
    loads = np.column_stack([outputs[f"N{i}"] for i in range(1, 5)])
    events, i = [], 0
    while i < len(t):
        if not off[i]:
            i += 1
            continue
        j = i
        while j + 1 < len(t) and off[j + 1]:
            j += 1
        wheels = sorted({int(k) + 1 for r in range(i, j + 1) for k in np.flatnonzero(loads[r] <= 0)})
        events.append(Event("liftoff", float(t[i]),
                            f"wheel(s) {wheels} off the ground from {t[i]:.3g} s to {t[j]:.3g} s"))
        i = j + 1
    return events


def _adaptive(rhs, events, t0, t1, x0, method, rtol, atol, output_dt):
    grid = time_grid(t0, t1, output_dt)
    try:
        sol = solve_ivp(rhs, (t0, t1), x0, method=method, rtol=rtol, atol=atol,
                        t_eval=grid, events=events or None)
    except ValueError as e:
        raise ParameterError(f"method = {method!r}: {e}") from None
    if sol.status == -1:
        raise SimulationError(f"solver failed at t = {sol.t[-1] if sol.t.size else t0:.6g} s: "
                              f"{sol.message}")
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


def _rk4(rhs, events, t0, t1, x0, dt, output_dt):
    """Classic RK4 with steps of at most ``dt`` that land on the output grid."""
    grid = time_grid(t0, t1, output_dt)
    x = np.asarray(x0, dtype=float)
    t = t0
    out_t, out_x = [], []
    ev_prev = [e(t, x) for e in events]
    for tg in grid[1:]:
        n = max(1, math.ceil((tg - t) / dt - 1e-9))
        h = (tg - t) / n
        for _ in range(n):
            k1 = np.asarray(rhs(t, x))
            k2 = np.asarray(rhs(t + h / 2, x + h / 2 * k1))
            k3 = np.asarray(rhs(t + h / 2, x + h / 2 * k2))
            k4 = np.asarray(rhs(t + h, x + h * k3))
            xn = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
            tn = t + h
            for i, e in enumerate(events):
                v = e(tn, xn)
                if ev_prev[i] > 0 >= v:  # falls through zero: interpolate the crossing
                    f = ev_prev[i] / (ev_prev[i] - v)
                    out_t.append(t + f * h)
                    out_x.append(x + f * (xn - x))
                    return np.array(out_t), np.array(out_x), (i, t + f * h)
                ev_prev[i] = v
            x, t = xn, tn
        out_t.append(t)
        out_x.append(x.copy())
    return np.array(out_t), np.array(out_x).reshape(-1, len(x0)), None
