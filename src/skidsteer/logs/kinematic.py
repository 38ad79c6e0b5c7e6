"""The kinematic yaw-rate baselines a drive-log model is judged against, fitted in closed form.

Every baseline maps the logged rim speeds ``v_L, v_R`` (m/s, ``ω r`` with the nominal wheel
radius: :mod:`skidsteer.logs.drivelog`) to the body yaw rate ``ψ̇`` (rad/s, REP-103 body z,
positive turning left, what the gyro's ``wz`` measures). ``t`` is the track (m, wheel
centre to wheel centre, ``vehicle.geometry.track``) and ``d = (v_R − v_L)/t`` (rad/s) the
ideal differential-drive yaw rate. Each prediction at tick ``t_k`` is the model's mean over
the log interval ``(t_{k−1}, t_k]``, as the gyro's value there is its box mean
(:func:`skidsteer.logs.drivelog.resample`) and ``v_k`` the rim speed held over it.

* ``differential_drive``: ``ψ̇ = d``; nothing fitted (no slip).
* ``constant_icr``: ``ψ̇ = χ d``. Martínez et al., "Approximating kinematics for tracked
  mobile robots", IJRR 24(10), 2005, and Mandow et al. (IROS 2007) put the instantaneous
  centres of rotation of the two sides at fixed lateral positions ``y_L, y_R``; the yaw rate
  is ``(v_R − v_L)/(y_L − y_R)``, so ``χ = t/(y_L − y_R)``. Fitted by linear least squares.
* ``chi_lag``: ``ψ̇ = χ x``, with ``x`` the side-speed difference through a first-order lag
  ``ẋ = (d − x)/τ_k`` (s). With ``d_k`` held over the interval, the state at the tick is
  ``x_k = d_k + (x_{k−1} − d_k) e`` and the interval mean ``x̄_k = d_k + (x_{k−1} − d_k)
  (τ_k/Δt)(1 − e)``, ``e = exp(−Δt/τ_k)`` (exact for the held input; own derivation), from
  ``x_0 = d_0``. ``τ_k = 0`` is ``constant_icr``. For fixed ``τ_k`` χ is linear least
  squares; ``τ_k`` is the minimiser of the profile SSE (a grid, then a bounded scalar
  search between the grid neighbours of the best point).
* ``chi_turn``: ``ψ̇ = (χ₀ + χ₁ κ) x`` with ``x`` the lagged side-speed difference of
  ``chi_lag`` and ``κ = |x| t/2 / (|v̄| + |x| t/2 + ε)`` the turn ratio of the lagged rim
  speeds (0 driving straight, 1 spinning in place; ``v̄`` the mean rim speed ``(v_L +
  v_R)/2`` through the same lag, ``ε`` = :data:`TURN_EPS`, so that κ = 0 at rest). The ICR
  of each side moves with the turning radius (Mandow et al., "Experimental kinematics for
  wheeled skid-steer mobile robots", IROS 2007, their table of ICR positions against the
  turn radius; Martínez et al. 2005), so χ is a function of κ; ``χ₀ + χ₁ κ`` is its first
  order in κ (own choice). For fixed ``τ_k``, ``(χ₀, χ₁)`` is linear least squares on ``[x,
  κ x]``; ``τ_k`` as for ``chi_lag``. On BorealTC, χ grows from about 0.5 in gentle turns to
  0.7 spinning in place on FLOORING and ICE (lagged speeds, ``|x| > 0.05`` rad/s, every run).
* ``extended_dd``: the extended differential drive with a per-side effective radius factor
  ``α_L, α_R`` and an ICR factor (Martínez et al. 2005; Baril et al., "Evaluation of
  skid-steering kinematic models for subarctic environments", CRV 2020, arXiv 2004.05131:
  ``ω = (α_R v_R − α_L v_L)/(χ_B t)`` with their track multiplier ``χ_B`` = ``1/χ`` here):
  ``ψ̇ = χ (α_R v_R − α_L v_L)/t``. From the yaw rate alone only the two products
  ``c_R = χ α_R`` and ``c_L = χ α_L`` are determined (linear least squares on
  ``[v_R/t, −v_L/t]``); they are reported with the normalisation ``α_L + α_R = 2``
  (``χ = (c_L + c_R)/2``), the forward speed (not logged as truth here) would fix the scale.

``best_kinematic`` is the one of these five with the lowest leave-one-run-out yaw-rate error
on the runs it is fitted on (:func:`fit_kinematic`: pooled RMSE over the held-out ticks of
an inner leave-one-run-out; nested inside an outer cross-validation fold, it sees that
fold's training runs only), refitted on all of them.

:class:`Residual` is not a baseline: it corrects the replayed physics' yaw rate by a
steering-efficiency factor linear in κ and ``|v̄|`` (``residual``, "physics + residual").

Fitted and scored on the same ticks as the replayed model: ``1 .. n−1`` of each run (tick 0
is the replay's initial condition). Only the rim speeds enter a prediction: no gyro.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..vehicle import ParameterError
from .drivelog import DriveLog

NAMES = ("differential_drive", "constant_icr", "chi_lag", "extended_dd", "chi_turn")
"""The kinematic baselines, simplest first (a tie in :func:`fit_kinematic` keeps the first)."""

LAG_BOUNDS = (0.0, 2.0)
"""s: the range of ``chi_lag``'s time constant (13 BorealTC ticks at the top)."""

LAG_GRID = np.concatenate([[0.0], np.geomspace(0.02, LAG_BOUNDS[1], 24)])
"""s: the grid on which ``chi_lag``'s profile SSE is evaluated before the bounded search."""


TURN_EPS = 1e-3
"""m/s: added to the denominator of ``chi_turn``'s turn ratio κ (κ = 0 at rest, not 0/0)."""


def side_difference(log: DriveLog, track: float) -> np.ndarray:
    """``d = (v_R − v_L)/t`` on every tick of ``log``, rad/s."""
    return (np.asarray(log.wheel_right, float) - np.asarray(log.wheel_left, float)) / track


def lagged(d: np.ndarray, t: np.ndarray, tau: float) -> np.ndarray:
    """Interval means ``x̄_k`` (k = 1..n−1) of ``d`` through the first-order lag of time
    constant ``tau`` (s), ``x_0 = d_0`` (module docstring)."""
    d = np.asarray(d, float)
    if tau <= 0.0:
        return d[1:].copy()
    dt = np.diff(np.asarray(t, float))
    e = np.exp(-dt / tau)
    c = (tau / dt) * -np.expm1(-dt / tau)
    x = float(d[0])
    out = np.empty(len(d) - 1)
    for k in range(1, len(d)):
        dk = d[k]
        out[k - 1] = dk + (x - dk) * c[k - 1]
        x = dk + (x - dk) * e[k - 1]
    return out


def turn_features(log: DriveLog, track: float, tau: float) -> tuple[np.ndarray, np.ndarray]:
    """``(x, κ)`` of ``chi_turn`` on ticks ``1 .. n−1`` (rad/s, 1): the lagged side-speed
    difference and the turn ratio of the lagged rim speeds (module docstring)."""
    x = lagged(side_difference(log, track), log.t, tau)
    mean = lagged((np.asarray(log.wheel_left, float) + np.asarray(log.wheel_right, float)) / 2,
                  log.t, tau)
    half = np.abs(x) * track / 2
    return x, half / (np.abs(mean) + half + TURN_EPS)


@dataclass(frozen=True)
class Kinematic:
    """One fitted baseline: ``name`` (of :data:`NAMES`) and its parameters
    (``chi``, 1; ``lag_s``, s; ``alpha_left``, ``alpha_right``, 1)."""

    name: str
    params: dict = field(default_factory=dict)

    def predict(self, log: DriveLog, track: float) -> np.ndarray:
        """Yaw rate (rad/s) on ticks ``1 .. n−1`` of ``log``."""
        p = self.params
        if self.name == "differential_drive":
            return side_difference(log, track)[1:]
        if self.name == "constant_icr":
            return p["chi"] * side_difference(log, track)[1:]
        if self.name == "chi_lag":
            return p["chi"] * lagged(side_difference(log, track), log.t, p["lag_s"])
        if self.name == "chi_turn":
            x, kappa = turn_features(log, track, p["lag_s"])
            return (p["chi"] + p["chi_turn"] * kappa) * x
        if self.name == "extended_dd":
            return p["chi"] * (p["alpha_right"] * np.asarray(log.wheel_right[1:], float)
                               - p["alpha_left"] * np.asarray(log.wheel_left[1:], float)) / track
        raise ParameterError(f"kinematic baseline {self.name!r}: must be one of {NAMES}")

    def to_dict(self) -> dict:
        return {"name": self.name, **self.params}

    @classmethod
    def from_dict(cls, d: dict) -> Kinematic:
        d = dict(d)
        return cls(d.pop("name"), d)


def _gyro(log: DriveLog) -> np.ndarray:
    if not log.has("wz"):
        raise ParameterError(f"{log.name}: fitting a kinematic baseline needs the gyro (wz)")
    return np.asarray(log.wz[1:], float)


def _ls1(x: np.ndarray, y: np.ndarray) -> float:
    sxx = float(x @ x)
    return float(x @ y) / sxx if sxx > 0 else 1.0


def _lag_fit(design, y: np.ndarray) -> tuple[float, np.ndarray]:
    """``(τ_k, c)``: the lag (s) minimising the profile SSE of the linear least squares
    ``design(τ_k) c ≈ y`` (a grid, then a bounded scalar search between the grid neighbours
    of the best point, kept only where it is lower), and ``c`` at it."""
    from scipy.optimize import minimize_scalar

    def solve(tau):
        a = design(tau)
        c = np.linalg.lstsq(a, y, rcond=None)[0] if np.any(a) else np.ones(a.shape[1])
        r = y - a @ c
        return float(r @ r), c

    prof = [solve(tau)[0] for tau in LAG_GRID]
    j = int(np.argmin(prof))
    lo, hi = LAG_GRID[max(j - 1, 0)], LAG_GRID[min(j + 1, len(LAG_GRID) - 1)]
    tau = float(minimize_scalar(lambda t: solve(t)[0], bounds=(lo, hi), method="bounded",
                                options={"xatol": 1e-4}).x) if hi > lo else float(lo)
    if solve(tau)[0] > prof[j]:
        tau = float(LAG_GRID[j])
    return tau, solve(tau)[1]


def fit_one(name: str, logs: list[DriveLog], track: float) -> Kinematic:
    """Fit baseline ``name`` on every tick ``1 .. n−1`` of ``logs`` (module docstring)."""
    if not logs:
        raise ParameterError("fitting a kinematic baseline needs at least one run")
    y = np.concatenate([_gyro(lg) for lg in logs])
    if name == "differential_drive":
        return Kinematic(name)
    if name == "constant_icr":
        x = np.concatenate([side_difference(lg, track)[1:] for lg in logs])
        return Kinematic(name, {"chi": _ls1(x, y)})
    if name == "chi_lag":
        ds = [(side_difference(lg, track), lg.t) for lg in logs]

        def design(tau):
            return np.concatenate([lagged(d, t, tau) for d, t in ds])[:, None]

        tau, c = _lag_fit(design, y)
        return Kinematic(name, {"chi": float(c[0]), "lag_s": tau})
    if name == "chi_turn":
        def design(tau):
            xk = [turn_features(lg, track, tau) for lg in logs]
            x = np.concatenate([a for a, _ in xk])
            return np.column_stack([x, x * np.concatenate([k for _, k in xk])])

        tau, c = _lag_fit(design, y)
        return Kinematic(name, {"chi": float(c[0]), "chi_turn": float(c[1]), "lag_s": tau})
    if name == "extended_dd":
        a = np.column_stack([np.concatenate([lg.wheel_right[1:] for lg in logs]) / track,
                             -np.concatenate([lg.wheel_left[1:] for lg in logs]) / track])
        c_r, c_l = np.linalg.lstsq(a, y, rcond=None)[0]
        chi = 0.5 * float(c_r + c_l)
        if chi == 0.0:
            return Kinematic(name, {"chi": 0.0, "alpha_left": 1.0, "alpha_right": 1.0})
        return Kinematic(name, {"chi": chi, "alpha_left": float(c_l) / chi,
                                "alpha_right": float(c_r) / chi})
    raise ParameterError(f"kinematic baseline {name!r}: must be one of {NAMES}")


@dataclass
class KinematicFit:
    """Every baseline of :data:`NAMES` fitted on the same runs, and the choice of
    ``best_kinematic``: ``loro_rmse`` is each baseline's pooled leave-one-run-out yaw-rate
    RMSE (rad/s) over those runs (empty with fewer than two runs), ``selection`` how the
    choice was made."""

    baselines: dict[str, Kinematic]
    best: str
    loro_rmse: dict[str, float]
    selection: str
    stack_weight: float | None = None
    stack_inner_rmse: dict[str, float] = field(default_factory=dict)
    residual: Residual | None = None

    def predictions(self, log: DriveLog, track: float) -> dict[str, np.ndarray]:
        """Every baseline's yaw rate on ticks ``1 .. n−1`` of ``log``, and ``best_kinematic``."""
        out = {n: k.predict(log, track) for n, k in self.baselines.items()}
        out["best_kinematic"] = out[self.best]
        return out

    def stacked(self, model: np.ndarray, best: np.ndarray) -> np.ndarray | None:
        """The stacked predictor ``w ψ̇_model + (1 − w) ψ̇_best`` (rad/s) with this fit's
        :attr:`stack_weight` ``w`` (:func:`skidsteer.logs.fit.stack_weight`); None without
        one."""
        if self.stack_weight is None:
            return None
        return self.stack_weight * model + (1.0 - self.stack_weight) * best

    def with_residual(self, model: np.ndarray, log: DriveLog, track: float) -> np.ndarray | None:
        """Physics + residual (:class:`Residual`, rad/s) on the model's ``model``; None
        without a fitted residual."""
        return None if self.residual is None else self.residual.predict(model, log, track)

    def to_dict(self) -> dict:
        return {"baselines": {n: k.to_dict() for n, k in self.baselines.items()},
                "best_kinematic": self.best, "loro_yaw_rate_rmse": self.loro_rmse,
                "selection": self.selection, "stack_weight": self.stack_weight,
                "stack_inner_loro_yaw_rate_rmse": self.stack_inner_rmse,
                "residual": None if self.residual is None else self.residual.to_dict()}

    @classmethod
    def from_dict(cls, d: dict) -> KinematicFit:
        return cls({n: Kinematic.from_dict(k) for n, k in d["baselines"].items()},
                   d["best_kinematic"], dict(d.get("loro_yaw_rate_rmse", {})),
                   d.get("selection", ""), d.get("stack_weight"),
                   dict(d.get("stack_inner_loro_yaw_rate_rmse", {})),
                   Residual.from_dict(d["residual"]) if d.get("residual") else None)


RESIDUAL_FEATURES = ("model", "turn_ratio_model", "speed_model")
"""The columns of :class:`Residual`'s regression, each a product with the physics yaw rate
``p`` (rad/s): ``p``, ``κ p`` (κ the turn ratio of :func:`turn_features`, 1) and ``|v̄| p``
(``v̄`` the lagged mean rim speed, m/s; the column is rad/s · m/s)."""


def residual_design(model: np.ndarray, log: DriveLog, track: float, lag: float) -> np.ndarray:
    """``(M, 3)`` columns of :data:`RESIDUAL_FEATURES` on ticks ``1 .. n−1`` of ``log``:
    the physics yaw rate ``model`` (rad/s, (M,)) times ``1``, ``κ`` and ``|v̄|`` (m/s), with
    κ and ``v̄`` through the first-order lag ``lag`` (s) of :func:`turn_features`. Causal:
    tick k uses the rim speeds up to k and the model's prediction at k, no gyro. ``|v̄|``
    below :data:`TURN_EPS` is 0."""
    p = np.asarray(model, float)
    x, kappa = turn_features(log, track, lag)
    vbar = np.abs(lagged((np.asarray(log.wheel_left, float)
                          + np.asarray(log.wheel_right, float)) / 2, log.t, lag))
    # a spin in place leaves round-off in v̄ (1e-17 m/s), which a least-squares fit would
    # scale up by 1e9 (seen on SANDY_LOAM): below TURN_EPS, as for κ, the robot is at rest
    vbar[vbar < TURN_EPS] = 0.0
    if p.shape != x.shape:
        raise ParameterError(f"{log.name}: {p.shape} model values for {x.shape} ticks")
    return np.column_stack([p, kappa * p, vbar * p])


@dataclass(frozen=True)
class Residual:
    """The physics + residual yaw rate ``ψ̇ = (c₀ + c₁ κ + c₂ |v̄|) p`` (rad/s): the slip
    model's prediction ``p`` with a steering-efficiency correction that moves with the turn
    ratio κ and the speed ``|v̄|`` (:func:`residual_design`). Steady-turn physics of the
    anisotropic Coulomb contact makes χ independent of the turn ratio (docs/logs.md, "Why
    the model can tie a kinematic model"), while skid-steer studies report the ICR moving
    with the turning radius and speed (Mandow et al., IROS 2007; Martínez et al., IJRR
    2005): the residual carries that dependence on top of the physics. ``coef`` =
    ``(c₀, c₁, c₂)`` (1, 1, s/m), ``lag_s`` the lag of κ and ``v̄`` (s). ``kept`` False: the
    inner leave-one-run-out found the physics alone better (``coef`` is then ``(1, 0, 0)``,
    the prediction the model's). ``inner_rmse``: that leave-one-run-out's pooled yaw-rate
    RMSE (rad/s) of ``model`` and ``residual``."""

    coef: tuple[float, float, float] = (1.0, 0.0, 0.0)
    lag_s: float = 0.0
    kept: bool = False
    inner_rmse: dict = field(default_factory=dict)

    def predict(self, model: np.ndarray, log: DriveLog, track: float) -> np.ndarray:
        """The yaw rate (rad/s) on ticks ``1 .. n−1`` of ``log`` from the model's ``model``."""
        if not self.kept:
            return np.asarray(model, float).copy()
        return residual_design(model, log, track, self.lag_s) @ np.asarray(self.coef, float)

    def to_dict(self) -> dict:
        return {"features": list(RESIDUAL_FEATURES), "coef": list(self.coef),
                "lag_s": self.lag_s, "kept": self.kept,
                "inner_loro_yaw_rate_rmse": self.inner_rmse}

    @classmethod
    def from_dict(cls, d: dict) -> Residual:
        return cls(tuple(float(c) for c in d["coef"]), float(d["lag_s"]), bool(d["kept"]),
                   dict(d.get("inner_loro_yaw_rate_rmse", {})))


RESIDUAL_RCOND = 1e-6
"""Relative singular-value cutoff of :class:`Residual`'s least squares. Its columns share one
scale (the physics yaw rate, times κ in [0, 1] and ``|v̄|`` of a few tenths of m/s), so a
direction of the design a million times weaker than the strongest is noise, not a
dependence, and is left out instead of given an arbitrary coefficient (in a SANDY_LOAM fold,
a speed column of 1e-12 of the others got a coefficient of −2e9 without the cutoff)."""


def _lstsq(a: np.ndarray, y: np.ndarray) -> np.ndarray:
    return np.linalg.lstsq(a, y, rcond=RESIDUAL_RCOND)[0]


def fit_residual(runs: list[tuple[DriveLog, np.ndarray]], track: float,
                 lag: float) -> Residual:
    """:class:`Residual` by linear least squares on every tick of ``runs``: each a training
    run and the physics yaw rate (rad/s) predicted for it by the vehicle the residual will
    correct (:func:`skidsteer.logs.fit.fit_extras` says why that one). Kept only where an
    inner leave-one-run-out over ``runs`` (each run's correction fitted on the others) gives
    a lower pooled yaw-rate RMSE than the physics alone; with fewer than three runs it is not kept (two runs leave one to fit a
    three-column correction on and one to judge it by, too few to trust)."""
    if len(runs) < 3:
        return Residual(lag_s=float(lag), inner_rmse={})
    a = [residual_design(p, lg, track, lag) for lg, p in runs]
    y = [_gyro(lg) for lg, _ in runs]
    sse_m = sse_r = 0.0
    n = 0
    for j in range(len(runs)):
        o = [i for i in range(len(runs)) if i != j]
        c = _lstsq(np.concatenate([a[i] for i in o]), np.concatenate([y[i] for i in o]))
        sse_r += float(np.sum((a[j] @ c - y[j]) ** 2))
        sse_m += float(np.sum((a[j][:, 0] - y[j]) ** 2))
        n += len(y[j])
    inner = {"model": math.sqrt(sse_m / n), "residual": math.sqrt(sse_r / n)}
    if sse_r >= sse_m:
        return Residual(lag_s=float(lag), inner_rmse=inner)
    c = _lstsq(np.concatenate(a), np.concatenate(y))
    return Residual(tuple(float(v) for v in c), float(lag), True, inner)


def fit_kinematic(logs: list[DriveLog], track: float) -> KinematicFit:
    """Fit every baseline on all ticks of ``logs`` and choose ``best_kinematic`` by an
    inner leave-one-run-out over ``logs`` (pooled RMSE over the held-out ticks; a tie keeps
    the simpler, earlier one of :data:`NAMES`). With a single run there is nothing to hold
    out: ``constant_icr`` is chosen, and ``selection`` says so."""
    fits = {n: fit_one(n, logs, track) for n in NAMES}
    if len(logs) < 2:
        return KinematicFit(fits, "constant_icr", {},
                            "one run: no leave-one-run-out possible, constant_icr by default")
    sse = dict.fromkeys(NAMES, 0.0)
    n = 0
    for i, held in enumerate(logs):
        train = logs[:i] + logs[i + 1:]
        y = _gyro(held)
        n += len(y)
        for name in NAMES:
            r = fit_one(name, train, track).predict(held, track) - y
            sse[name] += float(r @ r)
    loro = {k: math.sqrt(v / n) for k, v in sse.items()}
    best = min(NAMES, key=lambda k: loro[k])
    return KinematicFit(fits, best, loro,
                        f"lowest leave-one-run-out yaw-rate RMSE over {len(logs)} runs")


__all__ = ["LAG_BOUNDS", "LAG_GRID", "NAMES", "RESIDUAL_FEATURES", "TURN_EPS", "Kinematic",
           "KinematicFit", "Residual", "fit_kinematic", "fit_one", "fit_residual", "lagged",
           "residual_design", "side_difference", "turn_features"]
