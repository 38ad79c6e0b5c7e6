"""Current-driven replay: the logged motor currents in, the wheel speeds and the yaw rate out.

A kinematic model needs the wheel speeds; this one predicts them from the motor currents, the
one input of the drive a planner commands through the current loop. Two predictors, fitted on
the same training runs and replayed open loop over the same windows:

**The drive model** (:class:`DriveModel`). The robot and its two drivetrains as one rigid
body with two sides (the lumped skid-steer dynamics of Kozłowski & Pazderski, "Modeling and
control of a 4-wheel skid-steering mobile robot", Int. J. Appl. Math. Comput. Sci. 14(4),
2004, and Yu, Chuy, Collins & Hollis, "Dynamic modeling and power modeling of robotic
skid-steered wheeled vehicles", 2010). Frames REP-103 (x forward, y left, z up), SI.

Side ``s`` (L, R) carries the motor torque ``τ_s = η n K_t G i_s`` at its wheels (N·m; the
current ``i_s`` in A through the torque constant ``K_t``, the gear ratio ``G``, ``n`` motors a
side, the vehicle's ``[motor]`` table, :func:`skidsteer.physics.drive.motor_side_torque` without its
voltage limit, which the logged current already obeys; ``η`` is fitted). BorealTC logs
current magnitudes, so the sign of ``τ_s`` is the sign of the side's logged rim speed in the
same interval, and the same signed current ``s_s |i_s|`` is given to the ARX baseline.

With the rim speeds ``u_L, u_R`` (m/s), write ``v = (u_L + u_R)/2`` (forward speed, no
longitudinal slip) and ``d = (u_R − u_L)/2``. A side's wheels (rotating inertia ``J``,
kg·m², the vehicle's ``side_inertia``) push the body with ``F_s = τ_s/r − J u̇_s/r²``. The
body (mass ``m``, yaw inertia ``I_z``) translates under ``F_L + F_R`` and turns under
``(F_R − F_L) t/2``, its yaw rate ``ψ̇ = 2χ d/t`` (track ``t``, steering efficiency ``χ``,
fitted on the training ticks as the constant-ICR baseline's). So the two modes are
decoupled (own derivation from those two balances)::

    v̇ = A_v (s_L i_L + s_R i_R)/2 − c_v (s_L + s_R)/2 − b_v v
    ḋ = A_d I_d − c_d sgn(d) − b_d d,   I_d = (s_R i_R − s_L i_L)/2
    (d stays at 0 while |A_d I_d| ≤ c_d)

    A_v = 2 η_v n K_t G / (r (m + 2J/r²))            m/s² per A
    A_d = η_d n K_t G t / (r (2χ I_z/t + J t/r²))    m/s² per A

The yaw's friction is stick–slip (Karnopp, "Computer simulation of stick-slip friction in
mechanical dynamic systems", J. Dyn. Sys. Meas. Control 107, 1985): a skid-steered robot does
not start to turn until its side-torque difference overcomes the skid's resisting moment,
whatever the current imbalance of a straight run (on ICE it lowered the yaw-rate error from
0.092 to 0.086 rad/s, pooled; docs/logs-current.md).

**The window's start: the load and the speed loop.** The Husky's wheel-speed controller
(a PI loop on each side's rim speed; the vehicle file's ``speed_kp``, ``speed_ki``) answers
a load with current and holds the speed, so a window's first tick says two things that its
currents alone do not (own derivation; the structure of a speed servo, Franklin, Powell &
Emami-Naeini, "Feedback Control of Dynamic Systems", ch. 4: integral action holds the
speed against a constant disturbance):

* *the load of this run at this time.* The force the model's losses do not explain at the
  first tick, ``A I_0 − c σ_0 − b x_0`` (``I_0``, ``σ_0``: that tick's mode current and
  sign, ``x_0`` its speed), is load: the terrain's resistance of this run, which differs
  from run to run on ice or snow (a constant ``c`` cannot carry it). Its share ``λ``
  (fitted, 0–1) is held over the window as ``L = λ (A I_0 − c σ_0 − b x_0)``; in the
  turning mode ``L = 0`` where it starts stuck (static friction balances the drive). At
  ``λ = 1``, currents that stay at their start values keep the start speeds;
* *the commanded speed.* Commands are piecewise constant and the start speed is the last
  the loop held; the loop pulls back to it, ``−k (x − x_0)`` (``k``, 1/s, ≥ 0, fitted);
  ``k → ∞`` is the hold.

Each mode then reads ``ẋ = A I − c σ − b x − L − k (x − x_0)``: the same exact interval
solution with ``b + k`` for the viscous rate and ``L − k x_0`` for a held force. The ARX
baseline is offered the same information (below).

``c_v`` (m/s², ≥ 0) is the rolling resistance and the drivetrain's no-load loss (a
Coulomb force against each side's motion); ``c_d`` (m/s², ≥ 0) the skid's resisting moment
(the lateral Coulomb friction ``µ_y N`` at the wheels' distance from the centre, Yu et al.'s
``M_r``), and ``b_v, b_d`` (1/s, ≥ 0) the losses that grow with speed (tyre hysteresis, the
gears' and bearings' viscous drag). ``m, J, I_z, r, t, n K_t G`` come from the vehicle file;
``η_v, c_v, b_v, η_d, c_d, b_d`` and the start's ``λ_v, λ_d, k_v, k_d`` are fitted per
terrain on the training runs (:func:`fit_drive_model`), one ``η`` a mode. On BorealTC the
fitted ``η`` come out at 0.005–0.9, most far below any gear's: the logged current moves
mostly with the load (the wheel-speed controller answers a rut or a bump with current, and
the speed does not change), and only a small part of it accelerates the robot. So ``η`` here is the share of the
current's variation that is acceleration, a least-squares shrinkage, not the gears'
efficiency. Without a speed-dependent loss the speed is the integral of a small difference
of large torques: :func:`skidsteer.logs.replay.replay_window` with ``drive="current"`` (the
slip model at the preset's η = 1, no viscous term) drifts by 0.8 m/s RMS over the 6 s
windows of ICE/pro_00, eight times the rim speed's spread (docs/logs-current.md).

**The yaw rate's lag.** The gyro sees the body turn, which follows the wheels' speed
difference through the tyres' and drivetrain's compliance: the tread lag of the slip model
(:func:`skidsteer.physics.contact.tread_relaxation`; Pacejka's relaxation-length model,
"Tire and Vehicle Dynamics" 7.2, at one time constant). Both predictors' yaw rates pass
through a first-order lag ``τ`` from the window's first rim speeds' ``χ (u_R − u_L)/t``
(:func:`lag_yaw`), ``τ`` fitted on the training windows' yaw-rate error
(:func:`fit_yaw_lag`; 0 where no lag is better).

Timing, as in the speed replay (:mod:`skidsteer.logs.replay`): the logged value at ``t_k``
is the mean over ``(t_{k−1}, t_k]``; the current ``i_k`` (and sign ``s_k``) is held over that
interval (zero-order hold), and the model's interval mean is compared with ``u_k``. Between
the yaw's zero crossings each mode is linear with constant coefficients over an interval, so
each interval is integrated exactly: with ``x∞ = f/b`` (``f`` the held force) and ``e =
exp(−b Δt)``, the end value is ``x∞ + (x − x∞) e`` and the interval mean ``x∞ + (x −
x∞)(1 − e)/(b Δt)``; ``d``'s zero crossing inside an interval is found in closed form too.
A window starts at its first tick from the logged rim speeds (the first tick is the initial
state and is not scored).

**The ARX baseline** (:class:`ArxModel`): the linear first-order current-to-speed model, one
equation a side with cross-coupling (Ljung, "System Identification", 2nd ed., 4.2)::

    u_s[k] = a_s u_s[k−1] + a'_s u_o[k−1] + b_s i_s[k] + b'_s i_o[k] + c_s

(``o`` the other side, ``i`` the signed currents above), fitted by linear least squares on
every training tick (one step ahead, the logged speeds as regressors) and replayed open loop
from the same initial state. Given the window's start as the drive model is, ``c_s`` becomes
``c_s + e_s u_s[0] + e'_s u_o[0] + g_s i_s[0] + g'_s i_o[0]`` (four more regressors,
constant over a window; ``start=True``); both forms are scored (:func:`crossval_fold`).
Its yaw rate is the constant-ICR baseline's ``χ (û_R − û_L)/t`` on its predicted speeds,
the same ``χ`` as the drive model's.

**The hold reference** (:class:`Hold`): the window's first rim speeds held, no current at
all. The predictors are scored beside it (:func:`crossval_fold`). The hold is the drive
model's limit ``k → ∞`` (or ``η = 0``, ``λ = 1``), so the fit can learn it from the
training runs where their currents carry nothing.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, replace

import numpy as np

from ..vehicle import ParameterError, Vehicle
from .drivelog import DriveLog
from .fit import fit_steering_efficiency_ticks


def _check(log: DriveLog) -> None:
    for ch in ("current_left", "current_right"):
        if not log.has(ch):
            raise ParameterError(f"{log.name}: the current-driven replay needs the logged "
                                 f"motor currents ({ch} is missing)")


def signed_currents(log: DriveLog) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``(i_L, i_R, s_L, s_R)``: the signed side currents (A) and the signs of the logged rim
    speeds (BorealTC logs current magnitudes; the module docstring)."""
    _check(log)
    s_l, s_r = np.sign(log.wheel_left), np.sign(log.wheel_right)
    return s_l * np.abs(log.current_left), s_r * np.abs(log.current_right), s_l, s_r


def drive_gains(vehicle: Vehicle, chi: float, efficiency: float = 1.0) -> tuple[float, float]:
    """``(A_v, A_d)``, m/s² per A, from the vehicle file (module docstring)."""
    if vehicle.motor is None:
        raise ParameterError(f"vehicle {vehicle.name!r}: the current-driven replay needs the "
                             "[motor] table (see data/husky_a200.toml)")
    g, mo = vehicle.geometry, vehicle.motor
    ktg = efficiency * mo.motors_per_side * mo.torque_constant * mo.gear_ratio
    r, t, j = g.wheel_radius, g.track, mo.side_inertia
    a_v = 2 * ktg / (r * (vehicle.mass.mass + 2 * j / r**2))
    a_d = ktg * t / (r * (2 * chi * vehicle.mass.izz / t + j * t / r**2))
    return a_v, a_d


def lag_yaw(w: DriveLog, wz: np.ndarray, chi: float, track: float, tau: float) -> np.ndarray:
    """The yaw rate ``wz`` (rad/s, interval means on ticks ``1..n−1`` of window ``w``)
    through a first-order lag ``τ ÿ = wz − ẏ`` (``tau`` s; 0: none), from the window's
    first rim speeds' ``χ (u_R − u_L)/t`` (module docstring: the tread lag). Each interval
    exact (:func:`_mode`: ``ẏ = wz/τ − y/τ``, the input held), its mean returned."""
    if tau <= 0:
        return wz
    y0 = chi * (float(w.wheel_right[0]) - float(w.wheel_left[0])) / track
    return _mode(np.diff(w.t), y0, np.asarray(wz, dtype=float) / tau, 0.0, 1.0, 0.0, 1.0 / tau)


def fit_yaw_lag(model, wins: list[DriveLog]) -> float:
    """The lag ``τ`` (s, 0–3) of :func:`lag_yaw` that minimises ``model``'s yaw-rate error
    on every tick of the training windows ``wins`` (bounded scalar minimisation, scipy), or
    0 where no lag is better."""
    from scipy.optimize import minimize_scalar

    pred = [(w, model.predict(w)[2]) for w in wins if w.has("wz")]
    if not pred:
        return 0.0

    def sse(tau):
        return sum(float(np.sum((lag_yaw(w, p, model.chi, model.track, tau) - w.wz[1:]) ** 2))
                   for w, p in pred)

    best = minimize_scalar(sse, bounds=(1e-3, 3.0), method="bounded",
                           options={"xatol": 1e-3})
    return float(best.x) if best.fun < sse(0.0) else 0.0


@dataclass(frozen=True)
class DriveModel:
    """The fitted drive model (module docstring): ``efficiency_sum``/``efficiency_diff`` the
    modes' ``η``; ``gain_sum``/``gain_diff``: ``A_v, A_d`` at those (m/s² per A);
    ``coulomb_*`` m/s²; ``viscous_*`` 1/s; ``chi`` the steering efficiency; ``track`` m;
    ``load_*`` the start's load share ``λ``; ``servo_*`` the speed loop's ``k`` (1/s);
    ``yaw_lag`` ``τ`` (s)."""

    efficiency_sum: float
    efficiency_diff: float
    gain_sum: float
    gain_diff: float
    coulomb_sum: float
    viscous_sum: float
    coulomb_diff: float
    viscous_diff: float
    chi: float
    track: float
    load_sum: float = 0.0
    load_diff: float = 0.0
    servo_sum: float = 0.0
    servo_diff: float = 0.0
    yaw_lag: float = 0.0

    def to_dict(self) -> dict:
        return asdict(self)

    def predict(self, w: DriveLog) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(wheel_left, wheel_right, wz)`` on ticks ``1..n−1`` of window ``w`` (m/s, m/s,
        rad/s), open loop from its first tick."""
        il, ir, sl, sr = signed_currents(w)
        v, d = _modes(np.diff(w.t), float(w.wheel_left[0]), float(w.wheel_right[0]),
                      (il + ir)[1:] / 2, (ir - il)[1:] / 2, (sl + sr)[1:] / 2,
                      self.gain_sum, self.gain_diff, self.coulomb_sum,
                      self.viscous_sum, self.coulomb_diff, self.viscous_diff,
                      ((il + ir)[0] / 2, (ir - il)[0] / 2, (sl + sr)[0] / 2),
                      self.load_sum, self.load_diff, self.servo_sum, self.servo_diff)
        return v - d, v + d, lag_yaw(w, 2 * self.chi * d / self.track, self.chi, self.track,
                                     self.yaw_lag)


def _free(x0, f, b, t):
    """Value and integral over ``[0, t]`` of ``ẋ = f − b x`` from ``x0`` (f, b constant):
    ``x0 e + f φ₁`` and ``x0 φ₁ + f φ₂`` with ``e = exp(−b t)``, ``φ₁ = (1 − e)/b``, ``φ₂ =
    (b t − 1 + e)/b²``, by their series where ``b t`` is tiny (``t``, ``t²/2`` as ``b → 0``:
    the integrator)."""
    bt = b * t
    small = bt < 1e-6
    safe = np.where(small, 1.0, bt)
    e = np.exp(-bt)
    phi1 = np.where(small, t * (1 - bt / 2), -np.expm1(-safe) / safe * t)  # (1 − e)/b
    phi2 = np.where(small, t * t * (0.5 - bt / 6), (safe + np.expm1(-safe)) / safe**2 * t * t)
    return x0 * e + f * phi1, x0 * phi1 + f * phi2


def _mode(dt, x0, inp, sgn, gain, coulomb, viscous, load=0.0):
    """Interval means of one mode ``ẋ = f − b x`` with ``f = gain·inp − coulomb·sgn − load``
    held over each interval (module docstring; :func:`_free`). ``dt``, ``inp``, ``sgn``:
    (..., K); ``x0``, ``load``: (...)."""
    force = gain * inp - coulomb * sgn - np.asarray(load, dtype=float)[..., None]
    out = np.empty(np.shape(force))
    x = np.asarray(x0, dtype=float)
    for k in range(out.shape[-1]):
        x, integral = _free(x, force[..., k], viscous, dt[..., k])
        out[..., k] = integral / dt[..., k]
    return out


def _stick_slip(dt, x0, inp, gain, coulomb, viscous, load=0.0):
    """Interval means of ``ẋ = f − coulomb·sgn(x) − viscous·x``, ``f = gain·inp − load``,
    with sticking at ``x = 0`` while ``|f| ≤ coulomb`` (Karnopp's stick–slip friction model,
    "Computer simulation of stick-slip friction in mechanical dynamic systems", J. Dyn. Sys.
    Meas. Control 107, 1985), exact per interval: the free motion up to the zero crossing, if
    any, then stuck or off again in the drive's direction."""
    out = np.empty(np.shape(inp))
    x = np.broadcast_to(np.asarray(x0, dtype=float), out.shape[:-1]).copy()
    b = float(viscous)
    c = float(coulomb)
    load = np.asarray(load, dtype=float)
    for k in range(out.shape[-1]):
        f = gain * inp[..., k] - load
        h = dt[..., k]
        moving = x != 0
        sig = np.where(moving, np.sign(x), np.sign(f) * (np.abs(f) > c))
        fs = f - c * sig
        # zero crossing of the free motion (only when decelerating towards 0)
        toward = moving & (fs * sig < 0)
        xinf = np.where(b > 0, fs / max(b, 1e-300), np.inf)
        if b > 0:
            ratio = np.where(toward, -xinf / np.where(toward, x - xinf, 1.0), 2.0)
            tc = np.where(toward & (ratio > 0) & (ratio < 1), -np.log(np.clip(ratio, 1e-300,
                                                                             1)) / b, np.inf)
        else:
            tc = np.where(toward, -x / np.where(toward, fs, 1.0), np.inf)
        cross = tc < h
        t1 = np.where(cross, tc, h)
        x1, int1 = _free(x, fs, b, t1)
        # after a crossing: stuck, or away again in the drive's direction
        sig2 = np.sign(f) * (np.abs(f) > c)
        f2 = np.where(sig2 == 0, 0.0, f - c * sig2)  # stuck: static friction balances f
        x2, int2 = _free(0.0, f2, b, np.where(cross, h - t1, 0.0))
        x_end = np.where(cross, x2, x1)
        x_end = np.where(~moving & (sig == 0), 0.0, x_end)
        total = np.where(cross, int1 + int2, int1)
        total = np.where(~moving & (sig == 0), 0.0, total)
        out[..., k] = total / h
        x = x_end
    return out


def _start_loads(v0, d0, start, a_v, a_d, c_v, b_v, c_d, b_d, share_v, share_d):
    """The loads held over a window (m/s², module docstring): the shares ``share_v,
    share_d`` of each mode's force imbalance at the window's first tick, ``start = (i_sum0,
    i_diff0, s_sum0)`` the currents and signs of that tick. The turning mode's imbalance is
    zero where it starts stuck (static friction balances the drive)."""
    i_sum0, i_diff0, s_sum0 = start
    load_v = share_v * (a_v * i_sum0 - c_v * s_sum0 - b_v * v0)
    f0 = a_d * i_diff0
    sig0 = np.where(d0 != 0, np.sign(d0), np.sign(f0) * (np.abs(f0) > c_d))
    load_d = share_d * np.where(sig0 != 0, f0 - c_d * sig0 - b_d * d0, 0.0)
    return load_v, load_d


def _modes(dt, ul0, ur0, i_sum, i_diff, s_sum, a_v, a_d, c_v, b_v, c_d, b_d,
           start=None, share_v=0.0, share_d=0.0, servo_v=0.0, servo_d=0.0):
    """The two modes' interval means (module docstring): ``v`` with the sides' Coulomb
    loss in the logged directions, ``d`` with stick–slip yaw friction, each with the load
    of the window's start (:func:`_start_loads`; none without ``start``)."""
    v0, d0 = (ul0 + ur0) / 2, (ur0 - ul0) / 2
    load_v = load_d = 0.0
    if start is not None:
        load_v, load_d = _start_loads(v0, d0, start, a_v, a_d, c_v, b_v, c_d, b_d,
                                      share_v, share_d)
    # the speed loop's pull back to the start speed, −k (x − x0): more damping, less load
    v = _mode(dt, v0, i_sum, s_sum, a_v, c_v, b_v + servo_v, load_v - servo_v * v0)
    d = _stick_slip(dt, d0, i_diff, a_d, c_d, b_d + servo_d, load_d - servo_d * d0)
    return v, d


def _stack(wins: list[DriveLog]):
    """Pad the windows' ticks into (W, K) arrays with a mask (windows differ in length)."""
    k = max(len(w) - 1 for w in wins)
    shape = (len(wins), k)
    out = {name: np.zeros(shape) for name in ("dt", "i_sum", "i_diff", "s_sum", "ul", "ur",
                                              "wz")}
    mask = np.zeros(shape, dtype=bool)
    ul0, ur0 = np.zeros(len(wins)), np.zeros(len(wins))
    start = np.zeros((3, len(wins)))
    for j, w in enumerate(wins):
        il, ir, sl, sr = signed_currents(w)
        start[:, j] = (il[0] + ir[0]) / 2, (ir[0] - il[0]) / 2, (sl[0] + sr[0]) / 2
        m = len(w) - 1
        dts = np.diff(w.t)
        out["dt"][j] = np.median(dts)
        out["dt"][j, :m] = dts
        out["i_sum"][j, :m] = (il + ir)[1:] / 2
        out["i_diff"][j, :m] = (ir - il)[1:] / 2
        out["s_sum"][j, :m] = (sl + sr)[1:] / 2
        out["ul"][j, :m], out["ur"][j, :m] = w.wheel_left[1:], w.wheel_right[1:]
        if w.has("wz"):
            out["wz"][j, :m] = w.wz[1:]
        mask[j, :m] = True
        ul0[j], ur0[j] = w.wheel_left[0], w.wheel_right[0]
    return out, mask, ul0, ur0, tuple(start)


def fit_drive_model(vehicle: Vehicle, wins: list[DriveLog], chi: float | None = None,
                    start: bool = True) -> DriveModel:
    """Fit ``η_v, c_v, b_v, η_d, c_d, b_d`` and, with ``start``, the start's load shares
    ``λ_v, λ_d`` and the speed loop's rates ``k_v, k_d`` (module docstring) to the training
    windows ``wins`` by least squares on the open-loop rim-speed errors of every scored tick
    (both sides; ``scipy.optimize.least_squares`` within the physical bounds: all ≥ 0, λ ≤
    1). ``chi``: the steering efficiency (default: fitted on the windows' ticks, the
    constant-ICR baseline's); it sets ``A_d`` through ``I_z`` and the yaw rate ``2χ d/t``.
    Without ``start``, ``λ = k = 0``: the drive model of the window's speeds alone."""
    from scipy.optimize import least_squares

    if not wins:
        raise ParameterError("fit_drive_model: no training windows")
    a, mask, ul0, ur0, first = _stack(wins)
    if chi is None:
        chi = fit_steering_efficiency_ticks(((a["ur"] - a["ul"]) / vehicle.geometry.track)[mask],
                                            a["wz"][mask])[0]
    a_v1, a_d1 = drive_gains(vehicle, chi, 1.0)
    v_obs = ((a["ul"] + a["ur"]) / 2)[mask]
    d_obs = ((a["ur"] - a["ul"]) / 2)[mask]

    def full(p):  # (η_v, c_v, b_v, η_d, c_d, b_d, λ_v, λ_d, k_v, k_d)
        return list(p) if start else list(p) + [0.0] * 4

    def res(p):
        e_v, c_v, b_v, e_d, c_d, b_d, l_v, l_d, k_v, k_d = full(p)
        v, d = _modes(a["dt"], ul0, ur0, a["i_sum"], a["i_diff"], a["s_sum"],
                      e_v * a_v1, e_d * a_d1, c_v, b_v, c_d, b_d, first, l_v, l_d, k_v, k_d)
        # rim-speed errors: u_L − û_L = (v − v̂) − (d − d̂), u_R: (v − v̂) + (d − d̂)
        ev, ed = v[mask] - v_obs, d[mask] - d_obs
        return np.concatenate([ev - ed, ev + ed])

    n = 10 if start else 6
    x0 = [0.05, 0.05, 0.5, 0.05, 0.1, 0.5, 0.5, 0.5, 0.5, 0.5][:n]
    hi = [5.0, 5.0, 50.0, 5.0, 20.0, 50.0, 1.0, 1.0, 50.0, 50.0][:n]
    scale = [0.1, 0.1, 1.0, 0.1, 0.1, 1.0, 0.1, 0.1, 1.0, 1.0][:n]
    sol = least_squares(res, x0, bounds=([0.0] * n, hi), x_scale=scale)
    e_v, c_v, b_v, e_d, c_d, b_d, l_v, l_d, k_v, k_d = map(float, full(sol.x))
    model = DriveModel(e_v, e_d, e_v * a_v1, e_d * a_d1, c_v, b_v, c_d, b_d, float(chi),
                       vehicle.geometry.track, l_v, l_d, k_v, k_d)
    return replace(model, yaw_lag=fit_yaw_lag(model, wins))


@dataclass(frozen=True)
class ArxModel:
    """The ARX baseline (module docstring): ``coef[s] = (a, a', b, b', c)`` for side ``s``
    (0 left, 1 right), followed by ``(e, e', g, g')`` where it takes the window's start;
    ``chi``, ``track``, ``yaw_lag`` as :class:`DriveModel`."""

    coef: tuple[tuple[float, ...], tuple[float, ...]]
    chi: float
    track: float
    yaw_lag: float = 0.0

    def to_dict(self) -> dict:
        names = ("a", "a_cross", "b", "b_cross", "c", "start_speed", "start_speed_cross",
                 "start_current", "start_current_cross")
        return {"left": dict(zip(names, self.coef[0])), "right": dict(zip(names, self.coef[1])),
                "chi": self.chi, "track": self.track, "yaw_lag": self.yaw_lag}

    def predict(self, w: DriveLog) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """As :meth:`DriveModel.predict`."""
        il, ir, _, _ = signed_currents(w)
        ul, ur = float(w.wheel_left[0]), float(w.wheel_right[0])
        # the window's start (its first tick's speeds and currents) in the constant
        s_l = np.array([ul, ur, il[0], ir[0]])[: len(self.coef[0]) - 5]
        s_r = np.array([ur, ul, ir[0], il[0]])[: len(self.coef[1]) - 5]
        (a0, x0, b0, y0, c0), (a1, x1, b1, y1, c1) = self.coef[0][:5], self.coef[1][:5]
        c0 += float(np.dot(self.coef[0][5:], s_l))
        c1 += float(np.dot(self.coef[1][5:], s_r))
        out = np.empty((len(w) - 1, 2))
        for k in range(1, len(w)):
            ul, ur = (a0 * ul + x0 * ur + b0 * il[k] + y0 * ir[k] + c0,
                      a1 * ur + x1 * ul + b1 * ir[k] + y1 * il[k] + c1)
            out[k - 1] = ul, ur
        return out[:, 0], out[:, 1], lag_yaw(w, self.chi * (out[:, 1] - out[:, 0]) / self.track,
                                             self.chi, self.track, self.yaw_lag)


def fit_arx(wins: list[DriveLog], track: float, chi: float | None = None,
            start: bool = False) -> ArxModel:
    """Least squares of each side's ARX equation on every tick ``k ≥ 1`` of the training
    windows (regressors from the log: one step ahead), with ``start`` the window's first
    speeds and currents among them (module docstring); then its yaw lag
    (:func:`fit_yaw_lag`). ``chi`` as :func:`fit_drive_model`."""
    if not wins:
        raise ParameterError("fit_arx: no training windows")
    rows = {0: [], 1: []}
    ys = {0: [], 1: []}
    dd, wz = [], []
    for w in wins:
        il, ir, _, _ = signed_currents(w)
        ul, ur = w.wheel_left, w.wheel_right
        one = np.ones(len(w) - 1)
        st = [one * x for x in (ul[0], ur[0], il[0], ir[0])] if start else []
        so = [one * x for x in (ur[0], ul[0], ir[0], il[0])] if start else []
        rows[0].append(np.column_stack([ul[:-1], ur[:-1], il[1:], ir[1:], one, *st]))
        rows[1].append(np.column_stack([ur[:-1], ul[:-1], ir[1:], il[1:], one, *so]))
        ys[0].append(ul[1:])
        ys[1].append(ur[1:])
        if w.has("wz"):
            dd.append((ur[1:] - ul[1:]) / track)
            wz.append(w.wz[1:])
    coef = tuple(tuple(map(float, np.linalg.lstsq(np.concatenate(rows[s]),
                                                  np.concatenate(ys[s]), rcond=None)[0]))
                 for s in (0, 1))
    if chi is None:
        chi = fit_steering_efficiency_ticks(np.concatenate(dd), np.concatenate(wz))[0]
    model = ArxModel(coef, float(chi), track)  # type: ignore[arg-type]
    return replace(model, yaw_lag=fit_yaw_lag(model, wins))


@dataclass(frozen=True)
class Hold:
    """The reference that uses no current: each window's first rim speeds held (m/s), its
    yaw rate ``χ (u_R − u_L)/t`` from them. A current-driven predictor that does not beat it
    has learnt nothing from the currents."""

    chi: float
    track: float

    def predict(self, w: DriveLog) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """As :meth:`DriveModel.predict`."""
        m = len(w) - 1
        ul, ur = np.full(m, float(w.wheel_left[0])), np.full(m, float(w.wheel_right[0]))
        return ul, ur, self.chi * (ur - ul) / self.track


def crossval_fold(vehicle: Vehicle, train_logs: list[DriveLog], log: DriveLog) -> dict:
    """One leave-one-run-out fold: the drive model (:func:`fit_drive_model`, with the
    window's start) and the ARX baseline without (``arx``) and with the same start
    (``arx_start``) fitted on every replay window of ``train_logs``
    (:func:`skidsteer.logs.replay.windows`, the same χ for all), then replayed open loop
    over every window of the held-out ``log``, beside :class:`Hold`. Returns its scored
    ticks: ``{"t": (M,), "wheel_speed": {"logged", "model", "arx", "arx_start", "hold": (M,
    2) m/s, left and right}, "yaw_rate": {"logged", "model", "arx", "arx_start", "hold":
    (M,) rad/s}}`` (the contract of :func:`skidsteer.logs.score.current_hook`), and the
    fits. ``vehicle``: the fold's vehicle (its geometry, mass and ``[motor]`` table set the
    drive model's gains)."""
    from .replay import windows

    train = [w for lg in train_logs for w in windows(lg)]
    drive = fit_drive_model(vehicle, train)
    track = vehicle.geometry.track
    arx = fit_arx(train, track, chi=drive.chi)
    arx_start = fit_arx(train, track, chi=drive.chi, start=True)
    held = windows(log)
    out: dict = {"t": np.concatenate([w.t[1:] for w in held]),
                 "wheel_speed": {"logged": np.concatenate(
                     [np.column_stack([w.wheel_left[1:], w.wheel_right[1:]]) for w in held])},
                 "yaw_rate": {"logged": np.concatenate([w.wz[1:] for w in held])},
                 "fits": {"model": drive.to_dict(), "arx": arx.to_dict(),
                          "arx_start": arx_start.to_dict()}}
    for name, m in (("model", drive), ("arx", arx), ("arx_start", arx_start),
                    ("hold", Hold(drive.chi, drive.track))):
        pr = [m.predict(w) for w in held]
        out["wheel_speed"][name] = np.concatenate([np.column_stack(p[:2]) for p in pr])
        out["yaw_rate"][name] = np.concatenate([p[2] for p in pr])
    return out


__all__ = ["ArxModel", "DriveModel", "Hold", "crossval_fold", "drive_gains", "fit_arx",
           "fit_drive_model", "signed_currents"]
