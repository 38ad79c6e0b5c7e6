"""Replay a drive log through a model, and the kinematic baselines it is judged against.

**Windows.** A run is cut into consecutive windows of ``length`` seconds; each is one call
of :func:`skidsteer.simulate` (model ``"slip"``), started from the state the log gives at the
window's first tick: forward speed the mean of the two rim speeds, yaw rate the gyro's,
no side slip, and, for a vehicle with a dig-in (``[contact] dig_length``), the dig-in that
the run's log up to that tick gives (:func:`dig_history`). Short windows keep an open-loop
model from drifting away on a long run and bound the cost; the first tick of each window is
the initial condition and is not scored.

**Timing (no look-ahead).** The log value at ``t_k`` describes the interval
``(t_{k-1}, t_k]`` (:mod:`skidsteer.logs.drivelog`). So the wheels are prescribed the rim
speeds ``v_k`` over ``(t_{k-1}, t_k]`` (piecewise constant,
:class:`~skidsteer.physics.drive.PrescribedSpeed`), and every model output is compared as its mean
over the same interval, sampled ``SUBSTEPS`` times within it.

**Currents.** With prescribed wheels the model reports the side torque ``τ`` the wheels need
(``tau_left``/``tau_right``); the DC motor (:func:`skidsteer.physics.drive.motor_side_torque`,
winding inductance neglected) carries ``i = τ / (n K_t G)`` in each of the side's ``n``
motors. BorealTC logs the magnitude, so ``|i|`` is compared. The drivetrain's no-load
current (about 1.35 A for the Husky: a torque ``i₀ K_t G`` opposing the rotation) has the
form of the rolling-resistance moment ``f_r N r`` and is absorbed by the fitted ``f_r``.

**Torque replay** (``drive="current"``): the logged currents become side torques
``τ = n K_t G i`` (the sign of each side's rim speed, as BorealTC logs magnitudes) through the
motor model (:class:`~skidsteer.physics.drive.SampledTorque`); the model then predicts the wheel
speeds as well.

**Baselines** (yaw rate from the two rim speeds ``v_L, v_R`` and the track ``t``):

* ideal differential drive ``ψ̇ = (v_R − v_L)/t`` (no slip; nothing fitted);
* constant ICR / steering efficiency ``ψ̇ = χ (v_R − v_L)/t``. Mandow et al. (IROS 2007)
  place the instantaneous centres of rotation of the two treads at ``y_L, y_R``; their
  yaw rate is ``(v_R − v_L)/(y_L − y_R)``, i.e. ``χ = t/(y_L − y_R)``: one number either
  way, fitted by linear least squares on the training runs.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ..backends import SimulationError
from ..backends import fastest_backend as default_backend
from ..physics.contact import DIG_MIN_SPEED
from ..physics.drive import PrescribedSpeed, SampledTorque
from ..scenarios import InitialState
from ..simulate import simulate
from ..vehicle import ParameterError, Vehicle
from . import DEFAULT_WINDOW
from .drivelog import DriveLog
from .kinematic import side_difference

REPLAY_EVALUATIONS = 2_000_000
"""Evaluation cap of one replayed window (a stalled window is an error, not a hang)."""

SUBSTEPS = 4
"""Model output samples per log interval (their mean is compared with the log)."""

CLOCK_QUANTUM = 4096
"""1/s: the replay clock's resolution (see :func:`replay_window`)."""

@dataclass(frozen=True)
class Replay:
    """Model outputs on a window's log ticks ``1 .. n-1`` (interval means, SI).

    Attributes
    ----------
    t : (M,) s, log clock.  wz : (M,) rad/s.  vx : (M,) m/s (body forward speed).
    tau_left, tau_right : (M,) N·m, side torques.  load_left, load_right : (M,) N, side
    normal loads (N₁+N₃, N₂+N₄).  wheel_left, wheel_right : (M,) m/s rim speeds.
    """

    t: np.ndarray
    wz: np.ndarray
    vx: np.ndarray
    tau_left: np.ndarray
    tau_right: np.ndarray
    load_left: np.ndarray
    load_right: np.ndarray
    wheel_left: np.ndarray
    wheel_right: np.ndarray

    def currents(self, vehicle: Vehicle) -> tuple[np.ndarray, np.ndarray]:
        """Motor current magnitude per side, A: ``|τ| / (n K_t G)``."""
        mo = vehicle.motor
        k = mo.motors_per_side * mo.torque_constant * mo.gear_ratio
        return np.abs(self.tau_left) / k, np.abs(self.tau_right) / k


def windows(log: DriveLog, length: float = DEFAULT_WINDOW,
            max_windows: int | None = None) -> list[DriveLog]:
    """Consecutive windows of ``length`` s (at least 3 ticks each), each starting at the
    previous one's last tick, and a last, shorter window (at least 2 ticks) over the ticks
    after them, so that every tick ``1 .. n−1`` of the run is in exactly one window past its
    first tick (the scored ticks; :mod:`skidsteer.logs.score`). With ``max_windows``, at most
    that many of the full windows, spread evenly over the run (always the same ones:
    deterministic; no tail)."""
    if not length > 0:
        raise ParameterError(f"window = {length!r} s: must be positive")
    if max_windows is not None and not (float(max_windows).is_integer() and max_windows >= 1):
        raise ParameterError(f"max_windows = {max_windows!r}: must be a whole number of at "
                             "least 1 (or None: every window)")
    n_tick = max(3, round(length / log.dt) + 1)
    starts = list(range(0, len(log) - n_tick + 1, n_tick - 1))
    if not starts:
        starts = [0] if len(log) >= 3 else []
        n_tick = len(log)
    spans = [(s, s + n_tick) for s in starts]
    if max_windows is not None:
        if len(starts) > max_windows:
            pick = np.unique(np.round(np.linspace(0, len(starts) - 1, max_windows)).astype(int))
            spans = [spans[i] for i in pick]
    elif spans and spans[-1][1] < len(log):
        spans.append((spans[-1][1] - 1, len(log)))  # the tail: every tick is scored
    # each window keeps the run's log up to its first tick (meta "history", the past only)
    return [replace(log.slice(a, b), meta={**log.meta, "history": log.slice(0, a + 1)})
            for a, b in spans]


def dig_history(vehicle: Vehicle, log: DriveLog) -> tuple[float, float]:
    """The sides' dig-in at ``log``'s last tick, from its logged signals (the past only).

    :func:`skidsteer.physics.contact.dig_rate` on each interval ``(t_{k−1}, t_k]`` with the logged
    values held: the side's ground speed ``g = v̄ ∓ ψ̇ t/2`` from the mean rim speed ``v̄``
    (the replay's initial forward speed) and the gyro's ``ψ̇``, its slip ``σ = g − u``; the
    equation is linear in ``z`` with constant coefficients there, so each interval is
    integrated exactly: ``z_k = e_k z_(k−1) + (1 − e_k) z∞_k`` with ``z∞ = |σ|/s`` and
    ``e_k = exp(−s Δt_k / L)``, ``s = |σ| + |g| + min(|σ|, v_min)`` (``s = 0``: z kept).
    Starts on fresh ground (``z = 0``) at the log's first tick, so the last tick's is the sum
    ``Σ_k (1 − e_k) z∞_k Π_(j>k) e_j``, each product the exponential of a partial sum of ``log e`` (all ≤ 0: no
    overflow). ``(0, 0)`` for a vehicle without a dig-in or a log without a gyro."""
    length = vehicle.contact.dig_length if vehicle.contact is not None else 0.0
    if length == 0.0 or not log.has("wz") or len(log) < 2:
        return 0.0, 0.0
    ht = vehicle.geometry.track / 2
    vbar = 0.5 * (log.wheel_left + log.wheel_right)
    dts = np.diff(log.t)
    out = []
    for u, sign in ((log.wheel_left, -1.0), (log.wheel_right, 1.0)):
        g = (vbar + sign * ht * log.wz)[1:]
        a = np.abs(g - u[1:])
        s = a + np.abs(g) + np.minimum(a, DIG_MIN_SPEED)
        log_e = -s * dts / length
        after = np.cumsum(log_e[::-1])[::-1] - log_e  # Σ_(j>k) log e_j
        ratio = np.divide(a, s, out=np.zeros_like(a), where=s > 0)  # no travel: e = 1 anyway
        out.append(float(np.sum(-np.expm1(log_e) * ratio * np.exp(after))))
    return out[0], out[1]


def _interval_means(values: np.ndarray, m: int) -> np.ndarray:
    """Means of each run of ``SUBSTEPS`` samples after the first: (m*S + 1,) -> (m,)."""
    return values[1:1 + m * SUBSTEPS].reshape(m, SUBSTEPS).mean(axis=1)


def replay_window(vehicle: Vehicle, w: DriveLog, drive: str = "speed",
                  backend: str | None = None) -> Replay:
    """Simulate one window (module docstring): ``drive`` ``"speed"`` prescribes the logged
    rim speeds, ``"current"`` applies the logged currents as motor torque; ``backend`` as
    in :func:`skidsteer.simulate` (default :func:`default_backend`)."""
    m = len(w) - 1
    dts = np.diff(w.t)
    if np.ptp(dts) > 1e-6 * dts.mean():
        raise ParameterError(f"{w.name}: replay needs a uniform log clock (use resample)")
    # Simulated clock: the log interval rounded to a multiple of 1/4096 s, so that every
    # segment edge k*dt lands exactly on the output grid of step dt/SUBSTEPS (binary
    # fractions add without round-off); the shift is below 0.1 ms per tick.
    dt = round(float(dts.mean()) * CLOCK_QUANTUM) / CLOCK_QUANTUM
    edges = dt * np.arange(m + 1)
    zl, zr = dig_history(vehicle, w.meta.get("history", w.slice(0, 1)))
    init = InitialState(vx=float(0.5 * (w.wheel_left[0] + w.wheel_right[0])),
                        yaw_rate=float(w.wz[0]) if w.has("wz") else 0.0,
                        rim_left=float(w.wheel_left[0]), rim_right=float(w.wheel_right[0]),
                        dig_left=zl, dig_right=zr)
    if drive == "speed":
        inputs = PrescribedSpeed(tuple(edges[:-1]), tuple(map(float, w.wheel_left[1:])),
                                 tuple(map(float, w.wheel_right[1:])))
    elif drive == "current":
        if not (w.has("current_left") and w.has("current_right")):
            raise ParameterError(f"{w.name}: torque replay needs logged currents")
        mo = vehicle.motor
        k = mo.motors_per_side * mo.torque_constant * mo.gear_ratio
        tl = k * np.abs(w.current_left) * np.sign(w.wheel_left)
        tr = k * np.abs(w.current_right) * np.sign(w.wheel_right)
        # the value at t_k acts over (t_{k-1}, t_k]: hold it from t_{k-1} (zero-order hold)
        tt = np.repeat(edges, 2)[1:-1] + np.tile([0.0, -1e-9 * dt], m)
        inputs = SampledTorque(tt, np.repeat(tl[1:], 2), np.repeat(tr[1:], 2), source=w.name)
    else:
        raise ParameterError(f"drive = {drive!r}: must be 'speed' or 'current'")
    # simulate's own method: a stiff one for lagged treads, a dig-in or torque drive
    # (skidsteer.models.slip.method_for)
    tr_ = simulate(vehicle, inputs=inputs, duration=float(edges[-1]), initial=init,
                   model="slip", output_dt=dt / SUBSTEPS, max_evaluations=REPLAY_EVALUATIONS,
                   backend=backend or default_backend())
    out = tr_.outputs
    need = m * SUBSTEPS + 1
    if len(tr_.t) < need:
        raise ParameterError(f"{w.name}: the simulation returned {len(tr_.t)} samples, "
                             f"expected {need}")
    names = tr_.state_names
    rim = {}
    r = vehicle.geometry.wheel_radius
    for side in ("left", "right"):
        key = f"omega_{side}"
        if drive == "current" and key in names:
            rim[side] = _interval_means(tr_.states[:, names.index(key)] * r, m)
        else:
            rim[side] = getattr(w, f"wheel_{side}")[1:].astype(float)
    return Replay(
        t=w.t[1:], wz=_interval_means(tr_.velocity[:, 2], m),
        vx=_interval_means(tr_.velocity[:, 0], m),
        tau_left=_interval_means(out["tau_left"], m),
        tau_right=_interval_means(out["tau_right"], m),
        load_left=_interval_means(out["N1"] + out["N3"], m),
        load_right=_interval_means(out["N2"] + out["N4"], m),
        wheel_left=rim["left"], wheel_right=rim["right"])


def replay_windows(vehicle: Vehicle, wins: list[DriveLog], drive: str = "speed",
                   backend: str | None = None, errors: str = "raise") -> list:
    """:func:`replay_window` of every window of ``wins``, in order. On the compiled backend
    they run on one thread per core (:func:`skidsteer.batch.run_all`: its kernels release
    the GIL; each window is its own simulation, so the results are those of a loop); the
    scipy reference holds the GIL and runs them one by one. ``errors``: ``"raise"`` the
    first window's ``SimulationError``, or ``"return"`` it in that window's place."""
    from ..batch import run_all, threads

    if errors not in ("raise", "return"):
        raise ParameterError(f"errors = {errors!r}: must be 'raise' or 'return'")
    backend = backend or default_backend()
    out: list = [None] * len(wins)

    def one(i):
        try:
            out[i] = replay_window(vehicle, wins[i], drive, backend)
        except SimulationError as e:
            if errors == "raise":
                raise
            out[i] = e

    run_all(len(wins), one, threads() if backend == "compiled" else 1)
    return out


def differential_drive(vehicle: Vehicle, w: DriveLog) -> np.ndarray:
    """Ideal differential-drive yaw rate on ticks ``1..n-1``, rad/s: ``(v_R − v_L)/t``
    (:func:`skidsteer.logs.kinematic.side_difference`, the kinematic baselines' own)."""
    return side_difference(w, vehicle.geometry.track)[1:]


def autocorrelation_inflation(res: np.ndarray) -> float:
    """Variance inflation ``(1 + ρ₁)/(1 − ρ₁)`` of a mean-like estimate from residuals with
    lag-1 autocorrelation ``ρ₁`` (AR(1) effective sample size, e.g. Wilks, "Statistical
    Methods in the Atmospheric Sciences", 5.2.3); 1 for white residuals, clipped to [1, 100]."""
    r = np.asarray(res, dtype=float) - np.mean(res)
    den = float(r @ r)
    if den == 0 or len(r) < 3:
        return 1.0
    rho = float(r[1:] @ r[:-1]) / den
    rho = min(max(rho, 0.0), 0.99)
    return min((1 + rho) / (1 - rho), 100.0)


def rmse(a, b) -> float:
    d = np.asarray(a, dtype=float) - np.asarray(b, dtype=float)
    return float(np.sqrt(np.mean(d * d))) if d.size else float("nan")


__all__ = ["DEFAULT_WINDOW", "SUBSTEPS", "Replay", "autocorrelation_inflation", "default_backend",
           "differential_drive", "dig_history", "replay_window", "replay_windows", "rmse",
           "windows"]
