"""The closed loop: a controller called at its own rate under zero-order hold
(:func:`run_closed_loop`), and the tracking figures of the result (:class:`TrackingResult`).

Timing: the controller is called at ``t_k = k / rate`` (s); it sees the observation of
:mod:`skidsteer.control.observe` at ``t_k`` (after the sensor's latency, noise and
quantisation) and its output is held until ``t_{k+1}`` (zero-order hold, as the P3-AT's
firmware holds a command over its 10 Hz cycle). The plant (:class:`~skidsteer.control.plant.Plant`)
integrates its model over each hold with its full state carried across; samples come every
``output_dt`` s, which must divide the control period (a controller faster than the output
rate is refused).

Command mapping (``controller.command``):

* ``"cmd_vel"``: ``(v, ω)`` onto rim speeds ``u_l = v − ω t/2``, ``u_r = v + ω t/2`` (track
  ``t``; the ROS ``diff_drive_controller`` mapping), tracked by the vehicle's PI loop (model
  mode ``"pid"``; ``wheel_mode="speed"`` imposes them instead, as the thesis drove ADAMS);
* ``"wheel_speed"``: rim speeds (m/s) straight to the PI loop (or imposed);
* ``"torque"``: side torques (N·m) through the model's motor / torque envelope.

Tracking errors at every output sample: position error ``|p − p_r(t)|`` (m, CG in the plane),
heading error ``wrap(θ − θ_r(t))`` (rad). **Steady-state rule**: the figures named
``steady`` use the samples after the reference has completed its first lap (closed paths), or
after the first third of the run (open paths); the first pass's convergence is excluded.

**Infeasibility** (:meth:`TrackingResult.infeasible_segments`): before the run, the parts of
the path where the speed profile's drive limit (:attr:`Reference.cap`) is below
:data:`CRAWL` (the robot cannot hold even a crawl there: ``kind = "profile"``); during it,
the stretches where the robot is more than :data:`LAG_LIMIT` behind its reference point along
the path or :data:`ERROR_LIMIT` off it (``kind = "run"``), and, re-timed, where the clock
slowed (``kind = "retimed"``, with the speed shortfall). Each is named by its arc-length
range on the path (m, laps folded) and its times.

**Re-timing** (``retime=True``, path following, as nav2's Regulated Pure Pursuit and MPPI
follow a path rather than a clock): the reference is read at ``τ = t − delay`` and the
delay grows while the robot lags: over each control period ``dτ/dt = clip(1 − (e_a −
d₀)/d₁, 0, 1)`` with ``e_a`` the along-track distance the robot is behind its reference
point (m, reference frame), ``d₀`` = :data:`RETIME_START`, ``d₁`` = :data:`RETIME_SPAN`:
the reference waits for a robot that cannot keep its schedule instead of running away from
it. Errors are then measured against the re-timed reference; ``retime_delay_s`` says how far
behind the schedule the run ended. A re-timed cmd_vel run also learns the drive's saturation
(:func:`_saturation_cap`): a wheel that cannot reach its command lowers the turn-priority rim
cap to what it made, so the robot slows to turn rather than running wide.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from ..backends import SimulationError
from ..scenarios import InitialState
from ..vehicle import ParameterError
from .controllers import wrap
from .observe import Observation, Sensor
from .paths import Reference
from .plant import Plant

COMMANDS = ("cmd_vel", "wheel_speed", "torque")
CRAWL = 0.02
"""m/s: a profile capped below this is infeasible (the drive cannot hold the turn)."""
LAG_LIMIT = 0.10
"""m: a robot this far behind its reference point along the path has fallen off schedule."""
ERROR_LIMIT = 0.10
"""m: a position error beyond this is an infeasible stretch (the issue's 10 cm)."""
RETIME_START = 0.03
"""m: the along-track lag at which re-timing starts slowing the reference clock."""
RETIME_SPAN = 0.05
"""m: the further lag over which the clock slows to a stop."""


@dataclass
class TrackingResult:
    """A closed-loop run (SI, plane frame).

    Attributes
    ----------
    t : (N,) s. states : (N, k) the plant model's states. xy : (N, 2) CG in the plane, m.
    heading : (N,) rad. velocity : (N, 3) vx, vy m/s, wz rad/s, body axes.
    wheel_speeds : (N, 2) rad/s. inputs : (N, 2) what the plant held: rim speeds m/s
        (``pid``/``speed``) or side torques N·m. controls : (N, 2) the controller's output
        (``command`` units). reference : (N, 5) x, y, yaw, v, w of the reference at ``t``.
    control_times : (K,) s, when the controller ran. solve_times : (K,) s of CPU time of this
        process per call (the controller's computation; for MPC its solve; single-threaded
        with ``OMP_NUM_THREADS=1``, so this is its time on one core, which other processes on
        a shared machine do not inflate). wall_times : (K,) s of wall-clock time per call.
    torques : (N, 2) delivered side torques N·m (model output ``tau_*``; NaN for the unicycle).
    """

    t: np.ndarray
    states: np.ndarray
    xy: np.ndarray
    heading: np.ndarray
    velocity: np.ndarray
    wheel_speeds: np.ndarray
    inputs: np.ndarray
    controls: np.ndarray
    reference: np.ndarray
    control_times: np.ndarray
    solve_times: np.ndarray
    wall_times: np.ndarray
    torques: np.ndarray
    steady_from: float
    controller: str
    command: str
    mode: str
    model: str
    path: str
    vehicle: object = None
    terrain: object = None
    settings: dict = field(default_factory=dict)
    reference_obj: object = None
    clock: np.ndarray | None = None
    """(N,) s: the reference time each sample was measured against (``t`` unless re-timed)."""
    solver_failures: list = field(default_factory=list)

    def infeasible_segments(self) -> list[dict]:
        """The stretches of the module docstring (dicts, SI, keys with units)."""
        ref = self.reference_obj
        out = []
        if ref is None:
            return out
        lap = ref.path.length if ref.path.closed else math.inf

        def name(s0, s1):
            a, b = (s0 % lap, s1 % lap) if math.isfinite(lap) else (s0, s1)
            return {"s_from_m": round(float(a), 3), "s_to_m": round(float(b), 3),
                    "path_length_m": round(float(ref.path.length), 3)}

        if ref.cap is not None:
            one_lap = ref.s <= ref.path.length
            for i0, i1 in _runs(one_lap & (ref.cap < CRAWL)):
                out.append({"kind": "profile", **name(ref.s[i0], ref.s[i1]),
                            "speed_limit_m_s": float(np.min(ref.cap[i0:i1 + 1])),
                            "asked_speed_m_s": float(ref.speed),
                            "why": "the drive cannot hold a steady turn here (motor envelope)"})
        clock = self.t if self.clock is None else self.clock
        s_ref = np.interp(clock, ref.t, ref.s)
        rx, ry, rth, _ = ref.path.at(s_ref)
        d = self.xy - np.column_stack([rx, ry])
        lag = -(d[:, 0] * np.cos(rth) + d[:, 1] * np.sin(rth))  # > 0: robot behind
        pe = self.position_error
        for i0, i1 in _runs((lag > LAG_LIMIT) | (pe > ERROR_LIMIT)):
            out.append({"kind": "run", **name(s_ref[i0], s_ref[i1]),
                        "t_from_s": float(self.t[i0]), "t_to_s": float(self.t[i1]),
                        "max_position_error_m": float(np.max(pe[i0:i1 + 1])),
                        "max_lag_m": float(np.max(lag[i0:i1 + 1]))})
        if self.clock is not None:
            rate = np.gradient(self.clock, self.t)
            for i0, i1 in _runs(rate < 0.95):
                out.append({"kind": "retimed", **name(s_ref[i0], s_ref[i1]),
                            "t_from_s": float(self.t[i0]), "t_to_s": float(self.t[i1]),
                            "speed_shortfall": float(1.0 - np.mean(rate[i0:i1 + 1]))})
        return out

    @property
    def position_error(self) -> np.ndarray:
        """(N,) m."""
        return np.hypot(*(self.xy - self.reference[:, :2]).T)

    @property
    def heading_error(self) -> np.ndarray:
        """(N,) rad, ``wrap(θ − θ_r)``."""
        return np.angle(np.exp(1j * (self.heading - self.reference[:, 2])))

    def steady(self) -> np.ndarray:
        """Mask of the steady-state samples (rule in the module docstring)."""
        return self.t >= self.steady_from

    def metrics(self) -> dict:
        """The figures the CLI prints and writes (keys with units in their names)."""
        m = self.steady()
        if not m.any():
            raise ParameterError(f"duration = {self.t[-1]:g} s: ends before the steady-state "
                                 f"part begins at {self.steady_from:.3g} s (first lap); run "
                                 "longer")
        pe, he = self.position_error[m], self.heading_error[m]
        dt = np.gradient(self.t)
        effort = float(np.sqrt(np.sum(self.controls[m] ** 2 * dt[m, None]) / np.sum(dt[m])))
        out = {
            "rms_position_error_m": float(np.sqrt(np.mean(pe ** 2))),
            "max_position_error_m": float(np.max(pe)),
            "rms_heading_error_rad": float(np.sqrt(np.mean(he ** 2))),
            "max_heading_error_rad": float(np.max(np.abs(he))),
            "control_effort_rms": effort,
            "control_effort_unit": {"cmd_vel": "m/s, rad/s", "wheel_speed": "m/s",
                                    "torque": "N·m"}[self.command],
            "steady_state_from_s": float(self.steady_from),
            "steady_state_rule": STEADY_RULE,
            "whole_run_rms_position_error_m": float(np.sqrt(np.mean(self.position_error ** 2))),
            "mean_speed_m_s": float(np.mean(np.hypot(self.velocity[m, 0], self.velocity[m, 1]))),
            "max_speed_m_s": float(np.max(np.hypot(self.velocity[m, 0], self.velocity[m, 1]))),
            "asked_speed_m_s": float(self.settings.get("speed_mps", math.nan)),
        }
        out["infeasible_segments"] = self.infeasible_segments()
        if self.clock is not None:
            out["retime_delay_s"] = float(self.t[-1] - self.clock[-1])
        if self.controller == "mpc":
            out["failed_solves"] = len(self.solver_failures)
            out["rescued_solves"] = int(self.settings.get("rescued_solves", 0))
            out["failed_solve_detail"] = self.solver_failures[:20]
        if self.controller == "mpc" and len(self.solve_times):
            ms = 1e3 * self.solve_times
            wall = 1e3 * self.wall_times
            out["solve_time_ms"] = {"median": float(np.median(ms)), "max": float(np.max(ms)),
                                    "mean": float(np.mean(ms)),
                                    "wall_median": float(np.median(wall)),
                                    "wall_max": float(np.max(wall)),
                                    "p95": float(np.percentile(ms, 95)),
                                    "clock": "CPU time of the process (one core)"}
        return out


STEADY_RULE = ("samples after the reference completes its first lap (closed path) or after "
               "the first third of the run (open path)")


def _runs(mask):
    """``(first, last)`` index pairs of the runs of True in ``mask``."""
    m = np.asarray(mask, bool)
    if not m.any():
        return []
    e = np.diff(np.concatenate([[0], m.astype(int), [0]]))
    return list(zip(np.flatnonzero(e == 1), np.flatnonzero(e == -1) - 1))


def _steady_from(ref: Reference, duration: float, t=None, clock=None) -> float:
    if ref.path.closed:
        lap_t = float(np.interp(ref.path.length, ref.s, ref.t))
        if clock is None:
            return lap_t
        i = np.searchsorted(clock, lap_t)
        return float(t[min(i, len(t) - 1)])
    return duration / 3.0


class Retimed:
    """A :class:`Reference` read at ``t − delay`` (module docstring); ``delay`` (s) is set
    by the loop. Every other attribute is the reference's."""

    def __init__(self, base: Reference):
        self.base = base
        self.delay = 0.0

    def __getattr__(self, k):
        return getattr(self.base, k)

    def at(self, t: float):
        return self.base.at(t - self.delay)

    def at_arclength(self, s: float):
        return self.base.at_arclength(s)


def run_closed_loop(controller, reference: Reference, plant: Plant | None = None, *,
                    duration: float | None = None, rate: float = 10.0, output_dt: float = 0.01,
                    sensor: Sensor | None = None, initial: InitialState | None = None,
                    wheel_mode: str = "pid",
                    wheel_separation_multiplier: float = 1.0,
                    rim_speed_limit: float | None = None,
                    retime: bool = False, estimator=None, feedforward=None,
                    progress=None) -> TrackingResult:
    """Run ``controller`` on ``plant`` along ``reference`` (module docstring).

    ``progress(done, total, what)``, if given, is called after every hold interval
    (:class:`skidsteer.progress.Steps` shows it with the time left).

    Parameters
    ----------
    controller : an object with ``command`` (:data:`COMMANDS`), ``name``,
        ``reset(reference, vehicle)`` and ``__call__(obs, reference) -> (a, b)``
        (:mod:`skidsteer.control.controllers`).
    reference : :class:`~skidsteer.control.paths.Reference`.
    plant : default the slip model of the Pioneer 3-AT on flat ground, scipy backend.
    duration : s, default the reference's. rate : controller calls per second, Hz.
    output_dt : sample spacing, s; must divide ``1 / rate``.
    sensor : :class:`~skidsteer.control.observe.Sensor` (default perfect).
    initial : default at rest on the reference's start, heading along it.
    wheel_mode : ``"pid"`` (the vehicle's PI loop) or ``"speed"`` (rim speeds imposed) for
        speed commands.
    wheel_separation_multiplier : ``χ`` in the cmd_vel mapping ``u = v ∓ χ ω t/2`` (the ROS
        ``diff_drive_controller`` parameter of that name; a skid-steer's ICR expansion factor,
        :class:`skidsteer.control.limits.TurnTable`); 1 for perfect rolling.
    rim_speed_limit : m/s; a cmd_vel whose faster wheel would exceed it keeps its yaw rate and
        gives up speed: both rim speeds shift by the excess (turn priority, so a saturated
        outer wheel cannot stop the robot turning). None: no limit.
    retime : follow the path rather than the clock (module docstring).
    estimator : called on each (corrupted) observation, returns what the controller sees
        (e.g. :class:`skidsteer.control.estimate.IcrEkf`); None: the sensor's observation.
    feedforward : a :class:`skidsteer.control.limits.SteadyFeedforward` of the reference
        (cmd_vel controllers): the controller sees the observation in the steady turn's
        course frame and its ``(v, ω)`` is mapped to rims about the steady turn (replacing
        the ``χ`` mapping); None: the unicycle's view and the ``χ`` mapping. A controller's
        ``feedforward`` attribute narrows it: ``"rims"`` (the mapping only: a law with its
        own sideslip model), None (neither); default ``"course"`` (both).
    """
    plant = plant or Plant()
    sensor = sensor or Sensor()
    duration = reference.duration if duration is None else duration
    for nm, v, unit in (("rate", rate, "Hz"), ("output_dt", output_dt, "s"),
                        ("duration", duration, "s")):
        if isinstance(v, bool) or not (isinstance(v, (int, float)) and math.isfinite(v)
                                       and v > 0):
            raise ParameterError(f"{nm} = {v!r} {unit}: must be positive and finite")
    if rate * output_dt > 1.0 + 1e-9:
        raise ParameterError(f"rate = {rate:g} Hz: above the output rate 1/output_dt = "
                             f"{1 / output_dt:g} Hz; the controller cannot run faster than the "
                             "simulation samples (lower rate or output_dt)")
    period = 1.0 / rate
    n_sub = period / output_dt
    if abs(n_sub - round(n_sub)) > 1e-6:
        raise ParameterError(f"output_dt = {output_dt:g} s: must divide the control period "
                             f"1/rate = {period:g} s")
    if controller.command not in COMMANDS:
        raise ParameterError(f"controller.command = {controller.command!r}: must be one of "
                             f"{list(COMMANDS)}")
    if wheel_mode not in ("pid", "speed"):
        raise ParameterError(f"wheel_mode = {wheel_mode!r}: must be 'pid' or 'speed'")
    mode = "torque" if controller.command == "torque" else wheel_mode
    if plant.model.name == "unicycle" and mode == "pid":
        mode = "speed"
    plant.check_mode(mode)
    vehicle = plant.vehicle
    if isinstance(wheel_separation_multiplier, bool) or not (
            isinstance(wheel_separation_multiplier, (int, float))
            and math.isfinite(wheel_separation_multiplier) and wheel_separation_multiplier > 0):
        raise ParameterError(f"wheel_separation_multiplier = {wheel_separation_multiplier!r}: "
                             "must be positive and finite")
    ht = vehicle.geometry.track / 2
    hte = ht * wheel_separation_multiplier
    r0 = reference.at(0.0)
    if initial is None:
        initial = InitialState(x=r0.x, y=r0.y, heading=r0.yaw)
    base_ref = reference
    if retime:
        reference = Retimed(base_ref)
    clocks = []
    controller.reset(reference, vehicle)
    if estimator is not None:
        estimator.z = None  # starts again from the first observation
    rng = sensor.rng()
    lag = round(sensor.latency / output_dt)

    ff_mode = getattr(controller, "feedforward", "course")
    ff = feedforward if controller.command == "cmd_vel" and ff_mode else None
    x = plant.start(initial, mode)
    static_cap = math.inf if rim_speed_limit is None else float(rim_speed_limit)
    rim_cap = static_cap
    n_steps = math.ceil(duration / period - 1e-9)
    ts, xs, outs, ins, ctl = [], [], [], [], []
    ctimes, solve, wall = [], [], []
    hist_t, hist_x, hist_o = [0.0], [x], [None]
    last_cmd = (0.0, 0.0)
    for k in range(n_steps):
        t0 = k * period
        t1 = min((k + 1) * period, duration)
        j = max(len(hist_t) - 1 - lag, 0)
        obs = _observe(plant, hist_t[j], hist_x[j], hist_o[j], last_cmd, t0, mode)
        obs = sensor.corrupt(obs, rng)
        if estimator is not None:
            obs = estimator(obs)
        if retime and k > 0:  # what the controller sees decides how far behind it is
            r = base_ref.at(t0 - reference.delay)
            behind = (r.x - obs.x) * math.cos(r.yaw) + (r.y - obs.y) * math.sin(r.yaw)
            rate_k = min(max(1.0 - (behind - RETIME_START) / RETIME_SPAN, 0.0), 1.0)
            reference.delay += (1.0 - rate_k) * period
            if controller.command == "cmd_vel":
                rim_cap = _saturation_cap(rim_cap, last_cmd, obs, vehicle, period, static_cap)
        clocks.append(t0 - (reference.delay if retime else 0.0))
        if ff is not None:
            r_ff = reference.at(obs.t)
            if ff_mode == "course":
                obs = ff.course(obs, r_ff)
        c0, w0 = time.process_time(), time.perf_counter()
        a, b = controller(obs, reference)
        solve.append(time.process_time() - c0)
        wall.append(time.perf_counter() - w0)
        ctimes.append(t0)
        if not (math.isfinite(a) and math.isfinite(b)):
            raise SimulationError(f"controller {controller.name!r} returned ({a}, {b}) at "
                                  f"t = {t0:.6g} s")
        if controller.command == "cmd_vel":
            cmd = (a - b * hte, a + b * hte) if ff is None else ff.rims(a, b, r_ff)
            if rim_cap < math.inf:
                cmd = _turn_priority(cmd, rim_cap)
        else:
            cmd = (a, b)
        last_cmd = cmd
        tt, st, oo = plant.advance(x, cmd, mode, t0, t1, output_dt)
        if progress is not None:
            progress(k + 1, n_steps, f"closed loop, {duration:.3g} s simulated")
        first = 0 if k == 0 else 1
        ts.append(tt[first:])
        xs.append(st[first:])
        outs.append(oo[first:])
        ins.append(np.tile(cmd, (len(tt) - first, 1)))
        ctl.append(np.tile((a, b), (len(tt) - first, 1)))
        hist_t.extend(tt[1:])
        hist_x.extend(st[1:])
        hist_o.extend(oo[1:])
        if hist_o[0] is None:
            hist_o[0] = oo[0]
        x = st[-1]
    t = np.concatenate(ts)
    states = np.vstack(xs)
    outputs = np.vstack(outs)
    inputs = np.vstack(ins)
    controls = np.vstack(ctl)
    m = plant.model
    xy, heading, _, _ = m.geometry(states, plant.terrain, vehicle)
    heading = np.unwrap(heading)
    vel = plant.body_velocity(states, inputs)
    wheels = np.array([plant.wheel_speeds(s, o, c) for s, o, c in zip(states, outputs, inputs)])
    if m.name == "unicycle":
        wheels = inputs / vehicle.geometry.wheel_radius
        torques = np.full_like(inputs, np.nan)
    else:
        on = m.output_names
        torques = (outputs[:, [on.index("tau_left"), on.index("tau_right")]]
                   if "tau_left" in on else np.full_like(inputs, np.nan))
    clock = None
    if retime:
        ct = np.array(ctimes)
        cl = np.array(clocks)
        clock = t - np.interp(t, ct, ct - cl)  # the delay held over each period
    ref = base_ref.sample(t if clock is None else clock)
    return TrackingResult(
        t=t, states=states, xy=xy, heading=heading, velocity=vel, wheel_speeds=wheels,
        inputs=inputs, controls=controls, reference=ref, control_times=np.array(ctimes),
        solve_times=np.array(solve), wall_times=np.array(wall), torques=torques,
        steady_from=_steady_from(base_ref, duration, t, clock), controller=controller.name,
        command=controller.command, mode=mode, model=m.name, path=reference.path.name,
        vehicle=vehicle, terrain=plant.terrain,
        settings={"rate_hz": rate, "output_dt_s": output_dt, "backend": plant.backend,
                  "latency_s": lag * output_dt, "speed_mps": reference.speed,
                  "wheel_separation_multiplier": wheel_separation_multiplier,
                  "acceleration_mps2": reference.acceleration, "retime": bool(retime),
                  "rescued_solves": int(getattr(controller, "rescued", 0)),
                  "feedforward": ff_mode if ff is not None else None},
        reference_obj=base_ref, clock=clock,
        solver_failures=list(getattr(controller, "failures", [])))


SATURATION_TOLERANCE = 0.03
"""m/s: a rim this far below its command (towards zero) is taken as saturated."""
CAP_RELAX = 0.2
"""m/s²: how fast the learned rim cap relaxes back towards the static limit."""


def _saturation_cap(cap, cmd, obs, vehicle, period, static_cap):
    """The turn-priority rim cap of a re-timed run (module docstring): where a wheel runs
    more than :data:`SATURATION_TOLERANCE` below its command, the drive is saturated and the
    cap drops to the speed that wheel made (so turn priority gives up speed, not the turn,
    as regulated pure pursuit slows in turns); otherwise it relaxes by :data:`CAP_RELAX`
    per second back to ``static_cap``."""
    r = vehicle.geometry.wheel_radius
    for c, w in ((cmd[0], obs.omega_left), (cmd[1], obs.omega_right)):
        u = w * r
        if abs(c) > 0.05 and math.isfinite(u) and abs(u) < abs(c) - SATURATION_TOLERANCE:
            return max(abs(u), 0.05)
    return min(cap + CAP_RELAX * period, static_cap)


def _turn_priority(cmd, limit):
    """Shift both rim speeds so that neither exceeds ``limit`` in magnitude, keeping their
    difference (the yaw rate) where the limit allows it (``|u_r − u_l| ≤ 2 limit``)."""
    ul, ur = cmd
    hi = max(ul, ur)
    if hi > limit:
        ul, ur = ul - (hi - limit), ur - (hi - limit)
    lo = min(ul, ur)
    if lo < -limit:
        ul, ur = ul + (-limit - lo), ur + (-limit - lo)
    return (min(max(ul, -limit), limit), min(max(ur, -limit), limit))


def _observe(plant, t_meas, x, out, last_cmd, t, mode) -> Observation:
    m = plant.model
    if out is None:  # the very first call: outputs of the initial state under no command
        out = plant.initial_outputs(x, mode)
    vel = plant.body_velocity(np.atleast_2d(x), np.atleast_2d(last_cmd))[0]
    wl, wr = plant.wheel_speeds(x, out, last_cmd)
    if m.name == "unicycle":
        r = plant.vehicle.geometry.wheel_radius
        wl, wr = last_cmd[0] / r, last_cmd[1] / r
    xy, heading, pose, _ = m.geometry(np.atleast_2d(x), plant.terrain, plant.vehicle)
    return Observation(t=t, x=float(xy[0, 0]), y=float(xy[0, 1]), yaw=float(heading[0]),
                       vx=float(vel[0]),
                       vy=float(vel[1]), wz=float(vel[2]), omega_left=float(wl),
                       omega_right=float(wr), pose=tuple(map(float, pose[0])))


__all__ = ["COMMANDS", "STEADY_RULE", "TrackingResult", "run_closed_loop", "wrap"]
