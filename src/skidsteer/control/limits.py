"""What the robot can hold: the largest steady speed at each curvature and heading on a slope
(:func:`turn_limits`, a :class:`TurnTable`), from the model's own equations.

**Steady turn** (our derivation, from :func:`skidsteer.physics.contact.dynamics`): a path of
curvature ``κ`` (1/m, positive left) driven at speed ``v`` (m/s) is a steady turn with
``v_x = v``, ``ω = v κ`` (body axes), the heading ``ψ`` frozen at one value relative to the
uphill azimuth (``d = ψ − uphill``, rad; on flat ground it does not matter). With the rims
prescribed (model mode ``speed``), the unknowns ``z = (u_l, u_r, v_y)`` (rim speeds, lateral
velocity; m/s) solve the three balance equations

    v̇_x(z) = 0,   v̇_y(z) = 0,   ω̇(z) = 0

(the model's ``rhs`` at the state ``(ψ, v, v_y, vκ, u_l/r, u_r/r)``; centripetal and gravity
terms included), by :func:`scipy.optimize.root` (Powell hybrid). The model's outputs
``tau_left``, ``tau_right`` are then the side torques the rims need (N·m) and
``χ = (u_r − u_l)/(ω t)``, ``x_ICR = −v_y/ω`` its ICR expansion factor and offset
(Mandow et al., IROS 2007).

**The drive's limit**: a side at rim speed ``u`` can deliver the torques between
``τ_min(u)`` and ``τ_max(u)``: :func:`skidsteer.physics.drive.motor_side_torque` with the command at
its extremes (current limit, battery voltage against the back-EMF, gear losses, motor
friction), i.e. the torque the PI loop can get from the motor when it saturates. A turn at
``(κ, d)`` is held at ``v`` where both sides' needed torques lie inside their envelopes
with :data:`TORQUE_HEADROOM`; the largest such ``v`` is found by fixed-point iteration
``v ← v · u*/u`` on the binding side (``u*`` the largest rim speed at which the motor still
delivers the torque; the needed torque depends on ``v`` only through the friction band and the
centripetal term, so 4 iterations agree to 1e-3 m/s). Without a ``[motor]`` table, the
``[drive]`` envelope (:func:`skidsteer.physics.drive.envelope_clip`).

The table (:class:`TurnTable`) holds ``v_max`` over a grid of curvatures (both signs) and,
on a slope, :data:`N_HEADINGS` headings; :meth:`TurnTable.speed` interpolates it (linear in
``κ``, periodic linear in ``d``). Cached per (vehicle, terrain, model, backend options) with
:func:`functools.lru_cache` (vehicles and planes are frozen dataclasses, hashed by value), so
the benchmark's rows for one slope build it once (about 1 s flat, 3 s on a slope, quiet
machine).

**Along a path** (:func:`steady_feedforward`, a :class:`SteadyFeedforward`): the same steady
turn solved every :data:`FEEDFORWARD_SPACING` of the reference at its curvature, heading and
speed, for the loop to feed forward to kinematic laws: the sideslip ``β = atan2(v_y, v_x)``
the CG runs at and the rim speeds the turn needs (the class docstring derives their use).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from ..models import get as get_model
from ..physics.contact import MODE_CODES
from ..physics.terrain import Plane
from ..scenarios import InitialState
from ..vehicle import Vehicle

CURVATURES = (0.0, 0.002, 0.005, 0.01, 0.02, 0.05, 0.1, 0.2, 0.3, 0.5, 0.75, 1.0, 1.5, 2.0, 3.0, 5.0)
"""Curvature magnitudes of the table, 1/m (both signs are tabulated; beyond the last the
last value is used)."""
N_HEADINGS = 24
"""Headings relative to uphill tabulated on a slope (every 15°)."""
TORQUE_HEADROOM = 0.9
"""Fraction of the drive's torque envelope a planned steady turn may need (the rest is the
feedback's)."""
V_PROBE = 0.3
"""Speed of the first steady-turn solve, m/s."""


@dataclass(frozen=True)
class TurnTable:
    """Largest steady speed ``v_max`` (m/s), with ``chi`` and ``x_icr`` (m) of that turn, at
    ``curvature`` (K,) 1/m and heading-from-uphill ``heading`` (H,) rad; arrays (H, K).
    ``uphill`` (rad) is the terrain's azimuth, ``v_cap`` the vehicle's speed limit (m/s)."""

    curvature: np.ndarray
    heading: np.ndarray
    v_max: np.ndarray
    chi: np.ndarray
    x_icr: np.ndarray
    tau_need: np.ndarray
    uphill: float
    v_cap: float

    def _interp(self, table, kappa, path_heading):
        kappa = np.atleast_1d(np.asarray(kappa, float))
        k = np.clip(kappa, self.curvature[0], self.curvature[-1])
        if len(self.heading) == 1:
            return np.interp(k, self.curvature, table[0])
        d = np.mod(np.atleast_1d(np.asarray(path_heading, float)) - self.uphill, 2 * math.pi)
        h = np.append(self.heading, 2 * math.pi)
        tab = np.vstack([table, table[:1]])
        per_h = np.array([np.interp(k, self.curvature, row) for row in tab])  # (H+1, N)
        j = np.clip(np.searchsorted(h, d, side="right") - 1, 0, len(h) - 2)
        f = (d - h[j]) / (h[j + 1] - h[j])
        n = np.arange(len(k))
        return (1 - f) * per_h[j, n] + f * per_h[j + 1, n]

    def speed(self, kappa, path_heading=0.0) -> np.ndarray:
        """``v_max`` (m/s) at curvature(s) ``kappa`` (1/m) and path heading(s) (rad, plane
        frame)."""
        return self._interp(self.v_max, kappa, path_heading)

    def chi_at(self, kappa, path_heading=0.0) -> np.ndarray:
        """χ of the steady turn at ``kappa`` (1/m) and path heading (rad)."""
        return self._interp(self.chi, kappa, path_heading)

    def path_medians(self, path) -> tuple[float, float]:
        """``(χ, x_ICR)``: medians over the turning samples of ``path`` (curvature beyond
        the table's smallest non-zero one), (1, 0) for a path without turns."""
        _, _, th, k = path.at(path.s)
        turning = np.abs(k) >= self.curvature[self.curvature > 0][0]
        if not turning.any():
            return 1.0, 0.0
        chi = self._interp(self.chi, k[turning], th[turning])
        xi = self._interp(self.x_icr, k[turning], th[turning])
        good = np.isfinite(chi) & np.isfinite(xi)
        if not good.any():
            return 1.0, 0.0
        return float(np.median(chi[good])), float(np.median(xi[good]))


def _envelope(vehicle: Vehicle):
    """``(τ_min(u), τ_max(u))`` of one side at rim speed ``u`` (m/s), N·m."""
    from ..physics.drive import envelope_clip, motor_side_torque

    r = vehicle.geometry.wheel_radius
    mo = vehicle.motor
    if mo is not None:
        big = 1e9
        band = (vehicle.contact.slip_velocity if vehicle.contact else 1e-3) / r
        return (lambda u: motor_side_torque(-big, u / r, mo, band)[0],
                lambda u: motor_side_torque(big, u / r, mo, band)[0])
    d = vehicle.drive
    return (lambda u: envelope_clip(-1e9, u, d.max_side_torque, d.no_load_speed),
            lambda u: envelope_clip(1e9, u, d.max_side_torque, d.no_load_speed))


def _max_rim_speed(tau: float, tau_max, u_top: float) -> float:
    """Largest rim speed in [0, u_top] (m/s) at which ``tau_max(u) ≥ tau`` (bisection;
    ``tau_max`` decreases with ``u``); 0 where even standstill cannot deliver ``tau``."""
    if tau_max(u_top) >= tau:
        return u_top
    if tau_max(0.0) < tau:
        return 0.0
    lo, hi = 0.0, u_top
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        if tau_max(mid) >= tau:
            lo = mid
        else:
            hi = mid
    return lo


def steady_turn_state(vehicle: Vehicle, terrain: Plane, kappa: float, v: float,
                      heading: float = 0.0, model: str = "slip", guess=None):
    """The steady turn of the module docstring at curvature ``kappa`` (1/m), speed ``v``
    (m/s) and plane heading ``heading`` (rad): ``(state, (u_l, u_r), outputs, ok)`` with the
    model's full state (wheel speeds at the rims, PI integrals 0), the rim speeds (m/s), the
    model's outputs there and whether the root solve converged."""
    from scipy.optimize import root

    m = get_model(model)
    p = m.params(vehicle, terrain, None)
    code = MODE_CODES["speed"]
    ht = vehicle.geometry.track / 2
    w = v * kappa
    base = m.initial_state(InitialState(heading=heading, vx=v, yaw_rate=w), terrain, vehicle)
    names = m.state_names
    iv, il, ir = names.index("vy"), names.index("omega_left"), names.index("omega_right")
    r = vehicle.geometry.wheel_radius

    def state(z):
        x = base.copy()
        x[iv] = z[2]
        x[il], x[ir] = z[0] / r, z[1] / r
        return x

    def res(z):
        d = m.rhs(list(map(float, state(z))), float(z[0]), float(z[1]), code, p)[0]
        return [d[3], d[4], d[5]]

    z0 = guess if guess is not None else [v - 1.5 * w * ht, v + 1.5 * w * ht, 0.0]
    sol = root(res, z0, method="hybr", options={"xtol": 1e-10})
    ok = bool(sol.success) or float(np.max(np.abs(sol.fun))) < 1e-6
    z = sol.x
    out = m.rhs(list(map(float, state(z))), float(z[0]), float(z[1]), code, p)[1]
    return state(z), (float(z[0]), float(z[1])), np.asarray(out, float), ok


def _vmax_one(vehicle, terrain, model, kappa, heading, envelope, v_cap):
    tau_min, tau_max = envelope
    on = get_model(model).output_names
    il, ir = on.index("tau_left"), on.index("tau_right")
    t = vehicle.geometry.track
    v, guess = min(V_PROBE, v_cap), None
    chi = xi = tau_out = math.nan
    for _ in range(4):
        x, (ul, ur), out, ok = steady_turn_state(vehicle, terrain, kappa, v, heading, model,
                                                 guess)
        if not ok:
            return 0.0, math.nan, math.nan, math.nan
        guess = [ul, ur, x[get_model(model).state_names.index("vy")]]
        new = v_cap
        for u, tau in ((ul, out[il]), (ur, out[ir])):
            need = tau / TORQUE_HEADROOM if tau > 0 else tau
            if u <= 1e-9:
                continue
            if tau > 0:
                us = _max_rim_speed(need, tau_max, u * v_cap / v)
            else:  # braking: the envelope's lower side
                us = u * v_cap / v if tau_min(u) <= need else 0.0
            new = min(new, us * v / u)
        w = v * kappa
        chi = (ur - ul) / (w * t) if abs(w) > 1e-9 else math.nan
        xi = -guess[2] / w if abs(w) > 1e-9 else math.nan
        tau_out = max(out[il], out[ir])
        if abs(new - v) < 1e-3 or new <= 1e-3:
            v = new
            break
        guess = [g * max(new, 1e-3) / v for g in guess]  # the turn scales with v
        v = max(new, 1e-3)
    return float(v), float(chi), float(xi), float(tau_out)


@functools.lru_cache(maxsize=32)
def turn_limits(vehicle: Vehicle, terrain: Plane, model: str = "slip") -> TurnTable:
    """The :class:`TurnTable` of ``vehicle`` on ``terrain`` under ``model`` (module
    docstring; cached)."""
    from .paths import speed_limit

    v_cap = speed_limit(vehicle)
    env = _envelope(vehicle)
    ks = np.array(sorted({-k for k in CURVATURES} | set(CURVATURES)))
    heads = (np.array([0.0]) if terrain.slope == 0.0
             else np.arange(N_HEADINGS) * 2 * math.pi / N_HEADINGS)
    shape = (len(heads), len(ks))
    vm, chi, xi, tq = (np.empty(shape) for _ in range(4))
    for i, d in enumerate(heads):
        for j, k in enumerate(ks):
            vm[i, j], chi[i, j], xi[i, j], tq[i, j] = _vmax_one(
                vehicle, terrain, model, float(k), float(d + terrain.uphill), env, v_cap)
    return TurnTable(ks, heads, vm, chi, xi, tq, float(terrain.uphill), v_cap)


FEEDFORWARD_SPACING = 0.05
"""Arc length between the steady turns :func:`steady_feedforward` solves along a path, m
(the lemniscate's curvature changes by under 0.1 1/m over it)."""


@dataclass(frozen=True)
class SteadyFeedforward:
    """The steady turn along a reference (:func:`steady_feedforward`), for the cmd_vel loop.

    A skid-steer holding the path's turn at ``(κ, ψ)`` on a slope slides: its CG moves at the
    sideslip angle ``β = atan2(v_y, v_x)`` off its heading (rad; ``v_y = −x_ICR ω`` in a
    flat turn, plus the downhill creep on a slope), and its rims run at ``u_l, u_r`` (m/s)
    that no single ``χ`` gives (on 10° the steady turns' χ runs 1.18–1.61 with the heading).
    A kinematic law assumes a unicycle (``v_y = 0``, ``u = v ∓ χ ω t/2``); fed forward:

    * **course frame** (:meth:`course`): the law sees the heading ``θ + β_ss`` (the CG's
      course in the steady turn) and the body velocities rotated by ``−β_ss``, so that in
      the steady turn its unicycle is the CG's motion exactly (``ẋ = v cos(θ + β)``, ...);
    * **rims** (:meth:`rims`): the command ``(v, ω)`` is mapped about the steady turn,
      ``u_{l,r} = (v_r/v_ss) u_{l,r}^ss + (v − v_r) ∓ χ (ω − v_r dβ_ss/ds − ω_r) t/2``: the
      steady turn's rim speeds at zero tracking error (scaled by the reference's speed over
      the speed solved at), the ROS mapping with the path's median ``χ`` for the
      correction; the law's ``ω`` is the course's turn rate, the body turns slower by the
      rate at which the sideslip changes along the path.

    Arrays over one lap's arc length ``s`` (m, closed path; the whole path when open):
    ``speed`` (m/s, the profile's speed each turn was solved at), ``rim_left``,
    ``rim_right`` (m/s), ``beta`` (rad), ``dbeta_ds`` (rad/m). ``chi``: median χ;
    ``half_track`` m.
    """

    s: np.ndarray
    speed: np.ndarray
    rim_left: np.ndarray
    rim_right: np.ndarray
    beta: np.ndarray
    dbeta_ds: np.ndarray
    chi: float
    half_track: float
    length: float
    closed: bool

    def _at(self, s: float):
        """``(v_ss, u_l, u_r, β, dβ/ds)`` at arc length ``s`` (m, laps folded)."""
        s = s % self.length if self.closed else min(max(s, 0.0), self.length)
        return tuple(float(np.interp(s, self.s, a)) for a in
                     (self.speed, self.rim_left, self.rim_right, self.beta, self.dbeta_ds))

    def course(self, obs, ref):
        """``obs`` (:class:`~skidsteer.control.observe.Observation`) in the course frame of
        the steady turn at the reference point ``ref`` (:class:`~skidsteer.control.paths.
        RefPoint`): heading ``θ + β_ss``, ``(v_x, v_y)`` rotated by ``−β_ss``."""
        from dataclasses import replace

        b = self._at(ref.s)[3]
        c, s = math.cos(b), math.sin(b)
        return replace(obs, yaw=obs.yaw + b, vx=c * obs.vx + s * obs.vy,
                       vy=-s * obs.vx + c * obs.vy)

    def rims(self, v: float, w: float, ref):
        """Rim speeds (m/s, left, right) for the command ``(v, ω)`` (m/s, rad/s) at the
        reference point ``ref`` (class docstring)."""
        v_ss, ul, ur, _, db = self._at(ref.s)
        k = ref.v / v_ss if v_ss > 1e-6 else 0.0
        w_body = w - ref.v * db  # the course turns at ω + dβ/dt
        dv, dw = v - k * v_ss, (w_body - ref.w) * self.chi * self.half_track
        return (k * ul + dv - dw, k * ur + dv + dw)


def steady_feedforward(reference, vehicle: Vehicle, terrain: Plane, model: str = "slip",
                       chi: float = 1.0) -> SteadyFeedforward:
    """The :class:`SteadyFeedforward` of ``reference`` (:class:`~skidsteer.control.paths.
    Reference`): :func:`steady_turn_state` of ``vehicle`` on ``terrain`` under ``model`` at
    every :data:`FEEDFORWARD_SPACING` of one lap, at the point's curvature, heading and the
    profile's speed there (the drive limit of the profile, ``min(asked, cap)``; each solve
    starts from its neighbour's). ``chi``: the correction's χ (the path's median). A point
    whose solve fails keeps the unicycle's rims and ``β = 0``."""
    path = reference.path
    n = max(math.ceil(path.length / FEEDFORWARD_SPACING), 2)
    s = np.linspace(0.0, path.length, n + 1)
    cap = (np.full(len(reference.s), reference.speed) if reference.cap is None
           else np.minimum(reference.speed, reference.cap))
    lap = reference.s <= path.length
    v = np.maximum(np.interp(s, reference.s[lap], cap[lap]), 0.02)
    _, _, th, kap = path.at(s)
    ht = vehicle.geometry.track / 2
    iv = get_model(model).state_names.index("vy")
    ul, ur, beta = np.empty(len(s)), np.empty(len(s)), np.empty(len(s))
    guess = None
    for i in range(len(s)):
        w = v[i] * kap[i]
        nominal = (v[i] - chi * w * ht, v[i] + chi * w * ht)
        for g in ((guess, None) if guess is not None else (None,)):
            x, (a, b), _, ok = steady_turn_state(vehicle, terrain, float(kap[i]), float(v[i]),
                                                 float(th[i]), model, g)
            # the balance has spurious roots (the body sliding sideways, rims far off): a
            # steady turn's rims lie within the unicycle's by twice its speed
            ok = ok and abs(x[iv]) < v[i] and max(abs(a - nominal[0]),
                                                  abs(b - nominal[1])) < 2 * v[i]
            if ok:
                break
        if ok:
            ul[i], ur[i], beta[i] = a, b, math.atan2(x[iv], v[i])
            guess = [a, b, x[iv]]
        else:
            (ul[i], ur[i]), beta[i], guess = nominal, 0.0, None
    return SteadyFeedforward(s, v, ul, ur, beta, np.gradient(beta, s), float(chi), ht,
                             float(path.length), bool(path.closed))
