"""Fit a vehicle to drive logs of one terrain, predict unseen runs, and cross-validate.

What the logs determine (prescribed-speed replay, :mod:`skidsteer.logs.replay`):

* the **yaw rate** depends, for given wheel speeds, on the ratio ``ρ = µ_y/µ_x`` of the
  lateral to the longitudinal friction coefficient (anisotropic Coulomb contact: the tyre
  forces are ``µ N`` times a function of the slip *direction*, so scaling both coefficients
  scales every force and leaves the steady turning kinematics unchanged; only transients
  shorter than the log interval move, ``v/(µ g)`` ≈ 0.05 s). The steady yaw rate is then
  ``χ(ρ) (v_R − v_L)/t`` at every turn ratio: adding one speed to ``v_x`` and both rim speeds
  changes no slip (derivation in docs/logs.md, checked in tests/test_logs.py), so on
  prescribed-speed logs this model can differ from the constant-χ baseline only through
  transients and the window's initial state, unless the vehicle digs in;
* the **dig-in** (``[contact] dig_length`` L, :func:`skidsteer.physics.contact.dig_rate`): on soft
  ground a side that slips digs in over a slip travel of about L and its lateral friction
  rises, so a robot spinning in place turns less and less. It breaks the invariance above
  (the sinkage follows the slip *ratio*, not the slip). L is chosen among
  :data:`DIG_LENGTHS` (0: none) with the contact law, by the training yaw-rate error, each
  candidate with its own (τ, ρ) grid;
* the **motor currents** follow the side torques, which scale with ``µ_x`` at fixed ``ρ``
  (factor ``k = µ_x/µ_x0``), plus the rolling-resistance moment ``f_r N r`` (which also
  absorbs the drivetrain's no-load loss).

So the fit runs in two stages, each a least-squares problem with its own residual:

1. ``ρ`` from the gyro: every window is simulated once on a fixed grid of ``ρ``
   (:data:`RHO_GRID`, µ_x at the starting vehicle's value, ``f_r = 0``); the predicted yaw
   rates are interpolated between grid points by a cubic spline in ``ln ρ`` and the sum of
   squared yaw-rate errors is minimised over ``ln ρ`` (bounded, grid then
   ``scipy.optimize.minimize_scalar``). One simulation set per grid point serves every
   fold of the cross-validation.
2. ``(k, f_r)`` from the currents by ``scipy.optimize.least_squares`` on
   ``|k τ₀ + f_r r N sgn v| / (n K_t G) − |i_logged|`` with ``τ₀, N`` the stage-1 torques
   and side loads at the fitted ``ρ``. The additive form is how the rolling-resistance
   moment enters the wheel balance (:mod:`skidsteer.models.slip`); whatever the model does, every
   RMSE reported here comes from a fresh simulation of the fitted vehicle.
3. ``polish``: :data:`POLISH_STEPS` Gauss–Newton steps on ``ln ρ`` (spline Jacobian), each
   from a true simulation of the vehicle as fitted so far (``µ_x = k µ_x0`` and ``f_r``), then
   stage 2 again. The grid runs at the start vehicle's µ_x, and µ_x sets how fast the yaw
   transients are, so without this step ρ is biased wherever the logs hold transients (in
   the round trip, 0.709 for a true 0.700).

Confidence intervals: ``1.96 σ`` with ``σ² = s² (JᵀJ)⁻¹`` (Gauss–Newton covariance at the
optimum, ``s²`` the residual variance) inflated by ``(1 + ρ₁)/(1 − ρ₁)`` for the residuals'
lag-1 autocorrelation (:func:`~skidsteer.logs.replay.autocorrelation_inflation`): log
errors are not white. The cross-validation's spread across folds is the real check.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ..backends import SimulationError
from ..vehicle import ParameterError, Vehicle
from . import DEFAULT_MAX_WINDOWS, DIG_LENGTHS
from .drivelog import DriveLog
from .kinematic import KinematicFit, fit_kinematic, fit_one, fit_residual
from .replay import (
    DEFAULT_WINDOW,
    autocorrelation_inflation,
    default_backend,
    differential_drive,
    replay_windows,
    rmse,
    windows,
)
from .score import RunSeries, current_driven_scores, current_hook, score_run, summarize

RHO_GRID = np.geomspace(0.1, 8.0, 16)
"""Grid of µ_y/µ_x on which every window is simulated (log-spaced, 1.34× apart; the upper
end reaches the steering efficiency of about 0.03 that snow shows spinning in place)."""

LAWS: tuple[tuple[str, float | None], ...] = (("anisotropic", None),)
"""Contact laws fitted per terrain, ``(law, shear modulus K in m)``
(:mod:`skidsteer.physics.friction`); with several, each law's µy/µx is fitted and the law with the
smallest training yaw-rate error is kept (:func:`fit_laws`). The default is the anisotropic
Coulomb law alone: choosing among it and the shear-displacement law at K = 0.005, 0.015 and
0.04 m lowered the training error but raised the held-out error on BorealTC (ICE 0.96 -> 1.03
of the constant-χ baseline's, ASPHALT 1.00 -> 1.02; docs/notes/2026-12-23-drive-logs.md)."""

POLISH_STEPS = 2
"""Gauss–Newton steps on µy/µx from true simulations when a fit is polished."""

LAG_GRID = (0.0, 0.1, 0.2, 0.35, 0.5)
"""s: tread lags τ (``[contact] tread_lag``, :func:`skidsteer.physics.contact.tread_relaxation`) at
which every window is simulated, each at every ρ of :data:`RHO_GRID`; τ and ρ are fitted
together on the tensor-product cubic spline through the grid (module docstring). ``None``
instead (``simulate_grid(lags=None)``) keeps the start vehicle's τ."""

Z95 = 1.959964  # two-sided 95 % normal quantile


@dataclass(frozen=True)
class Estimate:
    """A fitted value with its standard error (NaN: no interval).

    ``determined``: the logs set it (fitted, or chosen among candidates by the training
    error); otherwise it was ``given`` by the caller (a single candidate) or kept from the
    start vehicle."""

    value: float
    stderr: float
    unit: str = "1"
    determined: bool = True
    given: bool = False

    @property
    def how(self) -> str:
        """How the value was found, for reports and vehicle-file comments."""
        if self.given:
            return "given, not fitted"
        if not self.determined:
            return "not determined: kept from the start vehicle"
        return "fitted" if math.isfinite(self.stderr) else "chosen: no interval"

    @property
    def ci95(self) -> tuple[float, float]:
        return (self.value - Z95 * self.stderr, self.value + Z95 * self.stderr)

    def to_dict(self) -> dict:
        lo, hi = self.ci95
        return {"value": self.value, "stderr": self.stderr, "ci95": [lo, hi],
                "unit": self.unit, "determined": self.determined, "given": self.given}


@dataclass
class Samples:
    """Every scored log tick of a set of windows, with the grid simulations (arrays (L, G, M)
    over the tread-lag and ρ grids, or (M,))."""

    run: np.ndarray            # (M,) index of the run each tick belongs to
    wz: np.ndarray             # (M,) gyro, rad/s
    dd: np.ndarray             # (M,) ideal differential drive, rad/s
    current: np.ndarray | None  # (M, 2) |i| left, right, A (None without currents)
    sgn: np.ndarray            # (M, 2) sign of the rim speeds
    grid_wz: np.ndarray        # (L, G, M): tread lags × ρ grid × ticks
    grid_tau: np.ndarray       # (L, G, M, 2) side torques, N·m
    grid_load: np.ndarray      # (L, G, M, 2) side loads, N
    windows: list = field(default_factory=list)  # (run index, window log)
    lags: np.ndarray = field(default_factory=lambda: np.zeros(1))  # (L,) s
    held: list = field(default_factory=list)  # grid points held at a lower ρ (simulate_grid)


def _base(vehicle: Vehicle) -> Vehicle:
    if vehicle.contact is None or vehicle.motor is None:
        raise ParameterError(f"vehicle {vehicle.name!r}: fitting logs needs the slip model's "
                             "[contact] and [motor] tables (see data/husky_a200.toml)")
    return vehicle


def _with(vehicle: Vehicle, rho: float, mu_x: float | None = None,
          fr: float | None = None, tau: float | None = None) -> Vehicle:
    mu = vehicle.tyre.friction_coefficient if mu_x is None else mu_x
    ch = {"contact.lateral_friction_coefficient": float(rho * mu),
          "tyre.friction_coefficient": float(mu)}
    if fr is not None:
        ch["tyre.rolling_resistance"] = float(fr)
    if tau is not None:
        ch["contact.tread_lag"] = float(tau)
    return vehicle.with_changes(**ch)


def law_vehicle(vehicle: Vehicle, law: str, shear_modulus: float | None,
                dig_length: float = 0.0) -> Vehicle:
    """``vehicle`` with contact ``law`` (and ``K``, m, for the shear-displacement law) and
    the dig length ``L`` (m, 0: none)."""
    ch: dict = {"contact.law": law, "contact.dig_length": float(dig_length)}
    if shear_modulus is not None:
        ch["contact.shear_modulus"] = float(shear_modulus)
    return vehicle.with_changes(**ch)


def law_label(law: str, shear_modulus: float | None, dig_length: float = 0.0) -> str:
    label = law if shear_modulus is None else f"{law} K={shear_modulus:g} m"
    return label if not dig_length else f"{label}, dig-in L={dig_length:g} m"


class GridCount:
    """One count over every grid simulation of a fit or a cross-validation (the bulk of its
    time: one replay of each window at each grid point), shown by ``steps(done, total,
    what)``, e.g. :class:`skidsteer.progress.Steps` (time left over the whole grid)."""

    def __init__(self, steps: Callable[[int, int, str], None], total: int):
        self.steps, self.total, self.done = steps, int(total), 0
        self.what = "grid simulations"  # the grid under way (:func:`simulate_laws` names it)

    def add(self, n: int) -> None:
        self.done += n
        self.steps(self.done, self.total, self.what)


def grid_simulations(logs: list[DriveLog], *, window: float = DEFAULT_WINDOW,
                     max_windows: int | None = DEFAULT_MAX_WINDOWS,
                     lags: tuple[float, ...] | None = LAG_GRID,
                     laws: tuple[tuple[str, float | None], ...] = LAWS,
                     digs: tuple[float, ...] = DIG_LENGTHS) -> int:
    """How many window replays :func:`simulate_laws` runs on ``logs``: windows × lags ×
    :data:`RHO_GRID` × laws × dig lengths."""
    wins = sum(len(windows(log, window, max_windows)) for log in logs)
    return wins * (1 if lags is None else len(lags)) * len(RHO_GRID) * len(laws) * len(digs)


def simulate_laws(vehicle: Vehicle, logs: list[DriveLog], *,
                  laws: tuple[tuple[str, float | None], ...] = LAWS,
                  window: float = DEFAULT_WINDOW, max_windows: int | None = DEFAULT_MAX_WINDOWS,
                  progress: Callable[[str], None] | None = None,
                  lags: tuple[float, ...] | None = LAG_GRID,
                  digs: tuple[float, ...] = DIG_LENGTHS,
                  count: GridCount | None = None) -> dict[tuple, Samples]:
    """:func:`simulate_grid` for every contact law of ``laws`` at every dig length of
    ``digs`` (m); keys ``(law, K, L)``, the first one's L the first of ``digs``; ``count``
    counts the replays (:func:`grid_simulations` of them)."""
    vehicle = _base(vehicle)
    if not laws:
        raise ParameterError("laws: at least one (law, shear_modulus) pair is needed")
    if not digs or any(not (math.isfinite(d) and d >= 0) for d in digs):
        raise ParameterError(f"digs = {digs!r}: at least one dig length, each a "
                             "non-negative number of metres (0: no dig-in)")
    out = {}
    for law, k in laws:
        for dig in digs:
            if progress:
                progress(f"  contact law {law_label(law, k, dig)}")
            if count is not None:
                count.what = f"grid simulations, {law_label(law, k, dig)}"
            out[(law, k, float(dig))] = simulate_grid(
                law_vehicle(vehicle, law, k, dig), logs, window=window,
                max_windows=max_windows, progress=progress, lags=lags, count=count)
    return out


def fit_laws(vehicle: Vehicle, grids: dict[tuple, Samples], train: np.ndarray | None = None,
             names: list[str] | None = None, polish: bool = False,
             lag: float | None = None) -> TerrainFit:
    """:func:`fit_samples` for every law of ``grids`` (from :func:`simulate_laws`); the one
    with the smallest training yaw-rate RMSE is returned (then polished), with every law's
    training RMSE in ``law_rmse``."""
    vehicle = _base(vehicle)
    fits = {key: fit_samples(law_vehicle(vehicle, *key), s, train=train, names=names, lag=lag)
            for key, s in grids.items()}
    best = min(fits, key=lambda key: fits[key].rmse["model"])
    fit = (fit_samples(law_vehicle(vehicle, *best), grids[best], train=train, names=names,
                       polish=True, lag=lag) if polish else fits[best])
    fit.law = law_label(*best)
    fit.shear_modulus = best[1]
    fit.parameters["dig_length"] = Estimate(best[2], math.nan, "m", len(grids) > 1,
                                            given=len(grids) == 1)
    fit.law_rmse = {law_label(*key): f.rmse["model"] for key, f in fits.items()}
    return fit


def simulate_grid(vehicle: Vehicle, logs: list[DriveLog], *, window: float = DEFAULT_WINDOW,
                  max_windows: int | None = DEFAULT_MAX_WINDOWS,
                  progress: Callable[[str], None] | None = None,
                  lags: tuple[float, ...] | None = LAG_GRID,
                  count: GridCount | None = None) -> Samples:
    """Simulate every window of ``logs`` at every (τ, ρ) of ``lags`` × :data:`RHO_GRID`
    (stage 1's data; ``lags=None``: the start vehicle's τ only).

    A window that cannot be simulated at a grid point (``SimulationError``: at the grid's
    high end a dug-in vehicle's lateral friction coefficient can reach 8, where the forces
    and the load transfer they cause swing faster than a solver can follow: docs/logs.md,
    "A warm-up") keeps its predictions at the next lower ρ of the same τ, so that the grid
    stays whole; the fit's notes name each such point (``Samples.held``). A window that
    fails at the lowest ρ is an error."""
    vehicle = _base(vehicle)
    for log in logs:
        if not log.has("wz"):
            raise ParameterError(f"{log.name}: fitting needs the gyro's yaw rate (wz)")
    wins = [(i, w) for i, log in enumerate(logs) for w in windows(log, window, max_windows)]
    if not wins:
        raise ParameterError("no log is long enough for one window (3 ticks)")
    has_i = all(log.has("current_left") and log.has("current_right") for log in logs)
    lag_values = (vehicle.contact.tread_lag,) if lags is None else tuple(map(float, lags))
    rows = {"wz": [], "tau": [], "load": []}
    held: list[str] = []
    for lag in lag_values:
        for lst in rows.values():
            lst.append([])
        below = None  # the previous ρ's (wz, tau, load) of every window
        for rho in RHO_GRID:
            veh = _with(vehicle, rho, fr=0.0, tau=lag)
            wz_r, tau_r, load_r = [], [], []
            reps = replay_windows(veh, [w for _, w in wins], errors="return")
            for k, ((_, w), rp) in enumerate(zip(wins, reps)):
                if isinstance(rp, SimulationError):
                    if below is None:
                        raise rp
                    held.append(f"{w.name} at t = {w.t[0]:.1f} s, µy/µx = {rho:.3g}, τ = "
                                f"{lag:g} s, dig length {vehicle.contact.dig_length:g} m: "
                                f"{rp}; held at µy/µx = {below[3]:.3g}")
                    if progress:
                        progress(f"  grid point held: {held[-1]}")
                    wz_r.append(below[0][k])
                    tau_r.append(below[1][k])
                    load_r.append(below[2][k])
                else:
                    wz_r.append(rp.wz)
                    tau_r.append(np.column_stack([rp.tau_left, rp.tau_right]))
                    load_r.append(np.column_stack([rp.load_left, rp.load_right]))
            if count is not None:
                count.add(len(wins))
            rows["wz"][-1].append(np.concatenate(wz_r))
            rows["tau"][-1].append(np.concatenate(tau_r))
            rows["load"][-1].append(np.concatenate(load_r))
            below = (wz_r, tau_r, load_r, rho)
    cur = (np.concatenate([np.column_stack([np.abs(w.current_left[1:]),
                                            np.abs(w.current_right[1:])]) for _, w in wins])
           if has_i else None)
    return Samples(
        run=np.concatenate([np.full(len(w) - 1, i) for i, w in wins]),
        wz=np.concatenate([w.wz[1:] for _, w in wins]),
        dd=np.concatenate([differential_drive(vehicle, w) for _, w in wins]),
        current=cur,
        sgn=np.concatenate([np.sign(np.column_stack([w.wheel_left[1:], w.wheel_right[1:]]))
                            for _, w in wins]),
        grid_wz=np.array(rows["wz"]), grid_tau=np.array(rows["tau"]),
        grid_load=np.array(rows["load"]), windows=wins, lags=np.array(lag_values), held=held)


@dataclass
class TerrainFit:
    """A fitted vehicle and what the fit says about itself.

    ``parameters``: ``friction_coefficient``, ``lateral_friction_coefficient``,
    ``rolling_resistance`` and their ratio ``lateral_ratio``; ``chi``: the constant-ICR
    baseline's steering efficiency, fitted on the same ticks. ``rmse``: in-sample yaw-rate
    RMSE (rad/s) of each model on the fitted ticks (spline-interpolated model).
    """

    vehicle: Vehicle
    runs: list[str]
    parameters: dict[str, Estimate]
    chi: Estimate
    rmse: dict[str, float]
    ticks: int
    at_bound: bool = False
    notes: list[str] = field(default_factory=list)
    law: str = ""
    shear_modulus: float | None = None
    law_rmse: dict[str, float] = field(default_factory=dict)
    kinematic: KinematicFit | None = None

    def to_dict(self) -> dict:
        return {"vehicle": self.vehicle.name, "runs": self.runs, "ticks": self.ticks,
                "contact_law": self.law or self.vehicle.contact.law,
                "shear_modulus": self.shear_modulus,
                "in_sample_yaw_rate_rmse_per_law": self.law_rmse,
                "parameters": {k: v.to_dict() for k, v in self.parameters.items()},
                "constant_icr_chi": self.chi.to_dict(), "in_sample_yaw_rate_rmse": self.rmse,
                "ratio_at_grid_bound": self.at_bound, "notes": self.notes,
                "kinematic": None if self.kinematic is None else self.kinematic.to_dict()}

    def report(self) -> str:
        lines = [f"fit of {self.vehicle.name} on {len(self.runs)} run(s), {self.ticks} ticks"]
        for k, e in list(self.parameters.items()) + [("constant_icr_chi", self.chi)]:
            lo, hi = e.ci95
            ci = f"95% CI [{lo:.4f}, {hi:.4f}] " if math.isfinite(e.stderr) else ""
            lines.append(f"  {k:30s} {e.value:8.4f}  {ci}{e.unit}   ({e.how})")
        lines.append("  in-sample yaw-rate RMSE (rad/s): " + ", ".join(
            f"{k} {v:.4f}" for k, v in self.rmse.items()))
        if self.law_rmse:
            lines.append(f"  contact law {self.law} (in-sample yaw-rate RMSE of each law: "
                         + ", ".join(f"{k} {v:.4f}" for k, v in self.law_rmse.items()) + ")")
        if self.kinematic is not None:
            k = self.kinematic
            lines.append("  kinematic baselines (every tick of the runs): " + "; ".join(
                f"{n} " + ", ".join(f"{p} {v:.4g}" for p, v in b.params.items())
                for n, b in k.baselines.items() if b.params))
            loro = ", ".join(f"{n} {v:.4f}" for n, v in k.loro_rmse.items())
            lines.append(f"  best_kinematic: {k.best} ({k.selection}"
                         + (f"; leave-one-run-out yaw-rate RMSE, rad/s: {loro}" if loro else "")
                         + ")")
            if k.stack_weight is not None:
                inner = ", ".join(f"{n} {v:.4f}" for n, v in k.stack_inner_rmse.items())
                lines.append(f"  stacked: {k.stack_weight:.3f} model + "
                             f"{1 - k.stack_weight:.3f} {k.best}"
                             + (f" (leave-one-run-out yaw-rate RMSE, rad/s: {inner})"
                                if inner else " (one run: the model alone)"))
            if k.residual is not None:
                r = k.residual
                inner = ", ".join(f"{n} {v:.4f}" for n, v in r.inner_rmse.items())
                lines.append(f"  residual: {'kept' if r.kept else 'not kept'}, coefficients "
                             + ", ".join(f"{v:.4f}" for v in r.coef)
                             + (f" (leave-one-run-out yaw-rate RMSE, rad/s: {inner})"
                                if inner else " (fewer than three runs)"))
        lines += [f"  note: {n}" for n in self.notes]
        return "\n".join(lines)


def _sse_table(s: Samples, mask: np.ndarray):
    """The tensor-product cubic spline of the grid's yaw rates on the ticks ``mask`` (in ln ρ
    per grid lag, then in τ through the lags: a spline is linear in its node values, so the
    τ step is a weighted sum of the L rows) and the sum of squared yaw-rate errors on a fine
    ``(ln ρ, τ)`` grid: ``(spl_wz, at, fine_u, fine_t, table)``, ``at(spl, u, t, du, dt)``
    evaluating a spline of the grid (or its derivatives) at ``(u, t)``."""
    from scipy.interpolate import CubicSpline

    y = s.wz[mask]
    lg = np.log(RHO_GRID)
    lags = np.asarray(s.lags, dtype=float)
    spl_wz = CubicSpline(lg, s.grid_wz[:, :, mask], axis=1)
    basis = CubicSpline(lags, np.eye(len(lags)), axis=0) if len(lags) > 1 else None

    def weights(t, nu=0):
        if basis is None:
            return np.ones(1) if nu == 0 else np.zeros(1)
        return basis(t, nu)

    def at(spl, u, t, du=0, dt=0):
        return np.tensordot(weights(t, dt), spl(u, du), axes=(0, 0))

    fine_u = np.linspace(lg[0], lg[-1], 121)
    fine_t = np.linspace(lags[0], lags[-1], 26) if basis is not None else lags[:1]
    pu = spl_wz(fine_u)  # (L, U, M)
    wt = np.array([weights(t) for t in fine_t])  # (T, L)
    d = np.einsum("tl,lum->utm", wt, pu) - y
    return spl_wz, at, fine_u, fine_t, np.einsum("utm,utm->ut", d, d)


def lag_profile(s: Samples, train) -> tuple[np.ndarray, np.ndarray, int]:
    """``(τ grid, profile, ticks)``: the smallest sum of squared yaw-rate errors over ρ at
    each τ of a fine grid, on the ticks of runs ``train`` (for a tread lag shared by
    terrains, :func:`crossval_terrains`)."""
    mask = np.isin(s.run, list(train))
    _, _, _, fine_t, table = _sse_table(s, mask)
    return fine_t, table.min(axis=0), int(mask.sum())


def shared_lag(profiles: list[tuple[np.ndarray, np.ndarray, int]]) -> float:
    """The tread lag (s) minimising ``Σ_T SSE_T(τ)/s²_T`` over terrains T: the Gaussian
    likelihood of one τ with each terrain's own residual variance ``s²_T`` (its smallest
    SSE over the ticks), so a noisy terrain does not outweigh a quiet one. Refined by a
    parabola through the best grid point and its neighbours."""
    t = profiles[0][0]
    total = sum(p / (max(p.min(), 1e-300) / n) for _, p, n in profiles)
    j = int(np.argmin(total))
    if 0 < j < len(t) - 1:
        a, b, c = total[j - 1], total[j], total[j + 1]
        den = a - 2 * b + c
        if den > 0:
            return float(t[j] + 0.5 * (a - c) / den * (t[1] - t[0]))
    return float(t[j])


def fit_samples(vehicle: Vehicle, s: Samples, train: np.ndarray | None = None,
                names: list[str] | None = None, polish: bool = False,
                lag: float | None = None) -> TerrainFit:
    """Stages 1 and 2 (module docstring) on the ticks of runs ``train`` (default all); with
    ``lag`` (s) the tread lag is that, not fitted."""
    from scipy.interpolate import CubicSpline
    from scipy.optimize import least_squares, minimize, minimize_scalar

    vehicle = _base(vehicle)
    runs = sorted(set(s.run.tolist())) if train is None else list(train)
    mask = np.isin(s.run, runs)
    y = s.wz[mask]
    lg = np.log(RHO_GRID)
    lags = np.asarray(s.lags, dtype=float)
    fit_lag = len(lags) > 1
    free_lag = fit_lag and lag is None
    spl_wz, at, fine_u, fine_t, sse_grid = _sse_table(s, mask)
    spl_tau = CubicSpline(lg, s.grid_tau[:, :, mask], axis=1)
    spl_load = CubicSpline(lg, s.grid_load[:, :, mask], axis=1)
    lo_t, hi_t = float(lags[0]), float(lags[-1])
    i0, j0 = np.unravel_index(int(np.argmin(sse_grid)), sse_grid.shape)

    def sse(x):
        d = at(spl_wz, x[0], x[1]) - y
        return float(d @ d)

    x0 = np.array([fine_u[i0], fine_t[j0]])
    if free_lag:
        sol = minimize(sse, x0, method="L-BFGS-B", bounds=[(lg[0], lg[-1]), (lo_t, hi_t)],
                       options={"ftol": 1e-12, "gtol": 1e-10})
        u_hat, t_hat = float(sol.x[0]), float(sol.x[1])
    else:
        t_hat = lo_t if lag is None else float(np.clip(lag, lo_t, hi_t))
        i0 = int(np.argmin([sse((u, t_hat)) for u in fine_u]))
        u_hat = float(minimize_scalar(lambda u: sse((u, t_hat)),
                                      bounds=(fine_u[max(i0 - 1, 0)],
                                              fine_u[min(i0 + 1, len(fine_u) - 1)]),
                                      method="bounded", options={"xatol": 1e-5}).x)
    notes: list[str] = []
    mu0 = vehicle.tyre.friction_coefficient
    fr0 = vehicle.tyre.rolling_resistance

    def currents(u, t):
        """Stage 2 at ln ρ = u, τ = t: (k, se_k, f_r, se_fr, determined)."""
        if s.current is None:
            return 1.0, math.nan, fr0, math.nan, False
        tau, load = at(spl_tau, u, t), at(spl_load, u, t)
        sg, meas = s.sgn[mask], s.current[mask]
        mo = vehicle.motor
        kt = mo.motors_per_side * mo.torque_constant * mo.gear_ratio
        r = vehicle.geometry.wheel_radius

        def cur_res(p):
            return (np.abs(p[0] * tau + p[1] * r * load * sg) / kt - meas).ravel()

        sol = least_squares(cur_res, [1.0, fr0], bounds=([0.02, 0.0], [10.0, 1.0]))
        rr = sol.fun
        s2i = float(rr @ rr) / max(len(rr) - 2, 1)
        try:
            cov = (np.linalg.inv(sol.jac.T @ sol.jac) * s2i * autocorrelation_inflation(rr))
            se = (float(math.sqrt(cov[0, 0])), float(math.sqrt(cov[1, 1])))
        except np.linalg.LinAlgError:
            se = (math.inf, math.inf)
        return float(sol.x[0]), se[0], float(sol.x[1]), se[1], True

    def jacobian(u, t):
        cols = [at(spl_wz, u, t, du=1)] + ([at(spl_wz, u, t, dt=1)] if free_lag else [])
        return np.column_stack(cols)

    k, se_k, fr, se_fr, determined = currents(u_hat, t_hat)
    res = at(spl_wz, u_hat, t_hat) - y
    if polish:
        # Gauss–Newton steps on (ln ρ, τ) from true simulations of the vehicle as fitted so
        # far (µx = k µx0 and f_r from the currents): the grid ran at the start vehicle's
        # µx, and µx sets the yaw transients' speed, so the grid's ρ is biased where the logs
        # hold transients; each step also corrects the spline's interpolation error
        wins = [w for (i, w) in s.windows if i in runs]
        for _ in range(POLISH_STEPS):
            veh = _with(vehicle, math.exp(u_hat), k * mu0, fr, t_hat)
            res = np.concatenate([r.wz for r in replay_windows(veh, wins)]) - y
            jac = jacobian(u_hat, t_hat)
            step = np.linalg.lstsq(jac, -res, rcond=None)[0]
            u_hat = float(np.clip(u_hat + step[0], lg[0], lg[-1]))
            if free_lag:
                t_hat = float(np.clip(t_hat + step[1], lo_t, hi_t))
            k, se_k, fr, se_fr, determined = currents(u_hat, t_hat)
        veh = _with(vehicle, math.exp(u_hat), k * mu0, fr, t_hat)
        res = np.concatenate([r.wz for r in replay_windows(veh, wins)]) - y
    jac = jacobian(u_hat, t_hat)
    n = len(y)
    s2 = float(res @ res) / max(n - 1, 1)
    try:
        cov = np.linalg.inv(jac.T @ jac) * s2 * autocorrelation_inflation(res)
        se_u = float(math.sqrt(cov[0, 0]))
        se_tau = float(math.sqrt(cov[1, 1])) if free_lag else math.nan
    except np.linalg.LinAlgError:
        se_u, se_tau = math.inf, math.inf if free_lag else math.nan
    tau = t_hat
    if lag is not None:
        notes.append(f"tread lag τ = {t_hat:.3g} s given (fitted on the runs of several "
                     "terrains: :func:`crossval_terrains`)")
    if free_lag and (t_hat <= lo_t + 1e-3 or t_hat >= hi_t - 1e-3):
        notes.append(f"tread lag τ = {t_hat:.3g} s is at the edge of its grid "
                     f"[{lo_t:g}, {hi_t:g}] s")
    rho = math.exp(u_hat)
    at_bound = bool(u_hat <= lg[0] + 1e-3 or u_hat >= lg[-1] - 1e-3)
    if at_bound:
        notes.append(f"µy/µx = {rho:.3g} is at the edge of the grid "
                     f"[{RHO_GRID[0]:g}, {RHO_GRID[-1]:g}]: the contact law cannot turn the "
                     "robot as little (or as much) as the gyro says")
    if determined and fr < 1e-6:
        notes.append("f_r is at its lower bound 0: the currents do not tell rolling "
                     "resistance from the friction scale on these runs (see the CIs)")
    mu_x = k * mu0
    se_mux = se_k * mu0 if determined else math.nan
    mu_y = rho * mu_x
    rel_k = se_k / k if determined else 0.0
    se_muy = mu_y * math.sqrt(se_u ** 2 + rel_k ** 2)
    fitted = _with(vehicle, rho, mu_x, fr, tau)
    chi, se_chi = fit_steering_efficiency_ticks(s.dd[mask], y)
    params = {
        "friction_coefficient": Estimate(mu_x, se_mux, "1", determined),
        "lateral_friction_coefficient": Estimate(mu_y, se_muy, "1", True),
        "lateral_ratio": Estimate(rho, rho * se_u, "1", True),
        "rolling_resistance": Estimate(fr, se_fr, "1", determined),
        "tread_lag": Estimate(tau, se_tau, "s", fit_lag),
    }
    if not determined:
        notes.append("no currents in the logs: µx and f_r are kept from the start vehicle; "
                     "only the ratio µy/µx is measured")
    notes += [f"grid point not simulated: {h}" for h in s.held]
    return TerrainFit(
        vehicle=fitted, runs=names or [str(i) for i in runs], parameters=params,
        chi=Estimate(chi, se_chi), ticks=n, at_bound=at_bound, notes=notes,
        rmse={"model": rmse(res + y, y), "differential_drive": rmse(s.dd[mask], y),
              "constant_icr": rmse(chi * s.dd[mask], y)})


def fit_steering_efficiency_ticks(dd: np.ndarray, wz: np.ndarray) -> tuple[float, float]:
    """χ and its standard error from ticks (see :func:`~skidsteer.logs.replay.
    fit_steering_efficiency`)."""
    sxx = float(dd @ dd)
    if sxx == 0:
        return 1.0, math.inf
    chi = float(dd @ wz) / sxx
    res = wz - chi * dd
    s2 = float(res @ res) / max(len(wz) - 1, 1)
    return chi, math.sqrt(s2 / sxx * autocorrelation_inflation(res))


def fit_logs(vehicle: Vehicle, logs: list[DriveLog], *, window: float = DEFAULT_WINDOW,
             max_windows: int | None = DEFAULT_MAX_WINDOWS, polish: bool = True,
             laws: tuple[tuple[str, float | None], ...] = LAWS,
             progress: Callable[[str], None] | None = None,
             digs: tuple[float, ...] = DIG_LENGTHS,
             steps: Callable[[int, int, str], None] | None = None) -> TerrainFit:
    """Fit ``vehicle`` to ``logs`` (one terrain), choosing the contact law among ``laws``
    and the dig length among ``digs``. See the module docstring. ``progress`` gets the
    fit's messages; ``steps(done, total, what)`` counts its grid simulations."""
    count = None if steps is None else GridCount(steps, grid_simulations(
        logs, window=window, max_windows=max_windows, laws=laws, digs=digs))
    grids = simulate_laws(vehicle, logs, laws=laws, window=window, max_windows=max_windows,
                          progress=progress, digs=digs, count=count)
    fit = fit_laws(vehicle, grids, names=[log.name for log in logs], polish=polish)
    fit.kinematic = fit_kinematic(logs, vehicle.geometry.track)
    fit_extras(vehicle, grids, logs, list(range(len(logs))), fit.kinematic, fit.vehicle,
               lag=fit.parameters["tread_lag"].value, window=window)
    return fit


# --------------------------------------------------------------------------------------------
# prediction


@dataclass
class Prediction:
    """One run replayed by a fitted vehicle and scored against the log (SI), on its ticks
    ``1 .. n−1`` (every replay window, the last partial one included).

    ``t`` (s), ``wz`` (gyro, rad/s), ``predictions``: the yaw rate (rad/s) of ``model`` and
    of every kinematic baseline (:mod:`skidsteer.logs.kinematic`: ``differential_drive``
    always, the fitted ones and ``best_kinematic`` where a :class:`KinematicFit` was given),
    ``vx`` (model forward speed, m/s), ``current`` and ``model_current`` ((M, 2) A or None),
    ``dt`` (s) the log interval before the first scored tick.
    """

    name: str
    terrain: str
    t: np.ndarray
    dt: float
    wz: np.ndarray
    predictions: dict[str, np.ndarray]
    vx: np.ndarray
    current: np.ndarray | None
    model_current: np.ndarray | None
    turning_fraction: float
    wheel_left: np.ndarray | None = None
    wheel_right: np.ndarray | None = None
    best_kinematic: str | None = None

    @property
    def model(self) -> np.ndarray:
        return self.predictions["model"]

    def series(self) -> RunSeries:
        return RunSeries(self.name, self.t, self.dt, self.wz, self.predictions)

    def scores(self) -> dict:
        out = {"run": self.name, "terrain": self.terrain,
               "turning_fraction": self.turning_fraction, **score_run(self.series())}
        if self.best_kinematic is not None:
            out["best_kinematic"] = self.best_kinematic
        if self.current is not None:
            out["current_rmse"] = {"model": rmse(self.model_current, self.current)}
        return out


TURNING_SPEED_DIFFERENCE = 0.1
"""m/s: a tick is *turning* when its rim speeds differ by more than this (the data README's
rule); a run with at least 10 % turning ticks is a turning run."""


def predict(vehicle: Vehicle, log: DriveLog, kinematic: KinematicFit | None = None, *,
            window: float = DEFAULT_WINDOW) -> Prediction:
    """Replay every window of ``log`` (the tail included) with ``vehicle``, and predict the
    same ticks with ideal differential drive and the baselines of ``kinematic`` (fitted on
    other runs; None: differential drive alone)."""
    vehicle = _base(vehicle)
    wins = windows(log, window)
    if not wins:
        raise ParameterError(f"{log.name}: {len(log)} ticks, too short to replay (at least 2)")
    reps = replay_windows(vehicle, wins)
    cat = np.concatenate
    t = cat([rp.t for rp in reps])
    if not np.array_equal(t, log.t[1:]):  # every tick 1 .. n-1, once (replay.windows)
        raise AssertionError(f"{log.name}: the replay windows do not cover every tick once")
    track = vehicle.geometry.track
    preds = {"model": cat([rp.wz for rp in reps]),
             "differential_drive": (log.wheel_right[1:] - log.wheel_left[1:]) / track}
    if kinematic is not None:
        preds.update(kinematic.predictions(log, track))
        stacked = kinematic.stacked(preds["model"], preds["best_kinematic"])
        if stacked is not None:
            preds["stacked"] = stacked
        residual = kinematic.with_residual(preds["model"], log, track)
        if residual is not None:
            preds["residual"] = residual
    has_i = log.has("current_left") and log.has("current_right")
    cur = (np.column_stack([np.abs(log.current_left[1:]), np.abs(log.current_right[1:])])
           if has_i else None)
    mcur = cat([np.column_stack(rp.currents(vehicle)) for rp in reps]) if has_i else None
    diff = np.abs(log.wheel_right[1:] - log.wheel_left[1:])
    return Prediction(
        name=log.name, terrain=log.terrain, t=t, dt=float(log.t[1] - log.t[0]),
        wz=np.asarray(log.wz[1:], float), predictions=preds,
        vx=cat([rp.vx for rp in reps]), current=cur, model_current=mcur,
        turning_fraction=float(np.mean(diff > TURNING_SPEED_DIFFERENCE)),
        wheel_left=np.asarray(log.wheel_left[1:], float),
        wheel_right=np.asarray(log.wheel_right[1:], float),
        best_kinematic=None if kinematic is None else kinematic.best)


# --------------------------------------------------------------------------------------------
# cross-validation


@dataclass
class CrossValidation:
    """Leave-one-run-out results of one terrain: one fit and one prediction per fold."""

    terrain: str
    folds: list[dict]
    fits: list[TerrainFit]
    predictions: list[Prediction]
    current_driven: list[dict] = field(default_factory=list)

    def pooled(self) -> dict:
        """RMSE over every held-out tick of the terrain, per predictor, and ratios."""
        p = self.predictions
        cat = np.concatenate
        wz = cat([x.wz for x in p])
        out = {k: rmse(cat([x.predictions[k] for x in p]), wz) for k in p[0].predictions}
        out["ratio_to_constant_icr"] = out["model"] / out["constant_icr"]
        out["ratio_to_differential_drive"] = out["model"] / out["differential_drive"]
        if all(x.current is not None for x in p):
            out["current_rmse"] = rmse(cat([x.model_current for x in p]),
                                       cat([x.current for x in p]))
        turning = [x for x in p if x.turning_fraction >= 0.1]
        out["turning_runs"] = len(turning)
        if turning:
            tw = cat([x.wz for x in turning])
            out["turning_model"] = rmse(cat([x.model for x in turning]), tw)
            out["turning_constant_icr"] = rmse(
                cat([x.predictions["constant_icr"] for x in turning]), tw)
        return out

    def spread(self) -> dict:
        """Fitted parameters across folds: mean, standard deviation, min, max."""
        out = {}
        for k in list(self.fits[0].parameters) + ["constant_icr_chi"]:
            v = np.array([f.chi.value if k == "constant_icr_chi" else f.parameters[k].value
                          for f in self.fits])
            out[k] = {"mean": float(v.mean()), "std": float(v.std(ddof=1)) if len(v) > 1
                      else 0.0, "min": float(v.min()), "max": float(v.max())}
        laws = [f.law for f in self.fits]
        out["contact_law"] = {law: laws.count(law) for law in dict.fromkeys(laws)}
        return out

    def to_dict(self) -> dict:
        """The folds, the pooled figures, the parameters' spread, and the scores of
        :func:`skidsteer.logs.score.summarize` at the top level (``runs``, ``ticks``,
        ``bootstrap``, ``yaw_rate_rmse``, ``heading_drift_5s_deg``), the folds' choice of
        ``best_kinematic`` (counts) and, where :func:`~skidsteer.logs.score.current_hook`
        found the module, ``current_driven``."""
        best = [f["best_kinematic"] for f in self.folds]
        out = {"terrain": self.terrain, **summarize([p.series() for p in self.predictions]),
               "best_kinematic_choice": {k: best.count(k) for k in dict.fromkeys(best)},
               "folds": self.folds, "pooled": self.pooled(), "parameter_spread": self.spread()}
        if self.current_driven:
            out["current_driven"] = current_driven_scores(self.current_driven)
        return out


def crossval(vehicle: Vehicle, logs: list[DriveLog], *, window: float = DEFAULT_WINDOW,
             max_windows: int | None = DEFAULT_MAX_WINDOWS, polish: bool = True,
             laws: tuple[tuple[str, float | None], ...] = LAWS,
             progress: Callable[[str], None] | None = None,
             lags: tuple[float, ...] | None = LAG_GRID,
             digs: tuple[float, ...] = DIG_LENGTHS) -> CrossValidation:
    """Leave one run out: fit on the others (stage 1 from the shared grid simulations, then
    ``polish``'s Gauss–Newton step from a true simulation of the training windows), predict
    the held-out run with a fresh simulation of the fitted vehicle. The tread lag is fitted
    per fold on the terrain's own runs (:func:`crossval_terrains` shares it)."""
    return crossval_terrains(vehicle, [logs], window=window, max_windows=max_windows,
                             polish=polish, laws=laws, progress=progress, lags=lags,
                             share_lag=False, digs=digs)[0]


def crossval_terrains(vehicle: Vehicle, terrains: list[list[DriveLog]], *,
                      window: float = DEFAULT_WINDOW,
                      max_windows: int | None = DEFAULT_MAX_WINDOWS, polish: bool = True,
                      laws: tuple[tuple[str, float | None], ...] = LAWS,
                      progress: Callable[[str], None] | None = None,
                      lags: tuple[float, ...] | None = LAG_GRID,
                      share_lag: bool = True,
                      digs: tuple[float, ...] = DIG_LENGTHS,
                      steps: Callable[[int, int, str], None] | None = None,
                      ) -> list[CrossValidation]:
    """:func:`crossval` of each terrain's runs, with one tread lag τ for the robot.

    The lag is the drivetrain's and the tyres' (:func:`skidsteer.physics.contact.tread_relaxation`),
    so with ``share_lag`` (and a lag grid) each fold's τ is fitted on every training run of
    every terrain: the held-out run's terrain without it, the other terrains whole
    (:func:`shared_lag`, from the first contact law's grid without a dig-in), and the fold's
    contact law, dig length, µy/µx, µx and f_r on its own terrain at that τ. Nothing of the
    held-out run enters its fit. ``steps(done, total, what)`` counts the grid simulations of
    every terrain together."""
    for logs in terrains:
        if len(logs) < 2:
            raise ParameterError(f"cross-validation needs at least two runs, got {len(logs)}")
    say = progress or (lambda msg: None)
    count = None if steps is None else GridCount(steps, sum(grid_simulations(
        logs, window=window, max_windows=max_windows, lags=lags, laws=laws, digs=digs)
        for logs in terrains))
    grids = []
    for logs in terrains:
        say(f"{logs[0].terrain or '?'}: {len(logs)} runs, simulating the (τ, µy/µx) grid of "
            f"{len(laws)} contact law(s) × {len(digs)} dig length(s) (backend "
            f"{default_backend()})")
        grids.append(simulate_laws(vehicle, logs, laws=laws, window=window,
                                   max_windows=max_windows, progress=progress, lags=lags,
                                   digs=digs, count=count))
    shared = share_lag and lags is not None and len(lags) > 1
    whole = [lag_profile(next(iter(g.values())), range(len(logs)))
             for g, logs in zip(grids, terrains)] if shared else []
    out = []
    current = current_hook()
    for t, (logs, g) in enumerate(zip(terrains, grids)):
        folds, fits, preds, cur = [], [], [], []
        for i, log in enumerate(logs):
            train = [j for j in range(len(logs)) if j != i]
            lag = (shared_lag([lag_profile(next(iter(g.values())), train)]
                              + whole[:t] + whole[t + 1:]) if shared else None)
            fit = fit_laws(vehicle, g, train=train, names=[logs[j].name for j in train],
                           polish=polish, lag=lag)
            # the baselines on every tick of the training runs, best_kinematic by an inner
            # leave-one-run-out over them: nothing of the held-out run
            fit.kinematic = fit_kinematic([logs[j] for j in train], vehicle.geometry.track)
            # the stacked predictor's weight and the residual by a leave-one-run-out inside
            # the training runs
            fit_extras(vehicle, g, logs, train, fit.kinematic, fit.vehicle, lag=lag,
                       window=window)
            pred = predict(fit.vehicle, log, fit.kinematic, window=window)
            sc = pred.scores()
            sc["parameters"] = {k: v.to_dict() for k, v in fit.parameters.items()}
            sc["constant_icr_chi"] = fit.chi.to_dict()
            sc["kinematic"] = fit.kinematic.to_dict()
            sc["contact_law"] = fit.law
            if current is not None:
                cur.append(current.crossval_fold(fit.vehicle, [logs[j] for j in train], log))
            folds.append(sc)
            fits.append(fit)
            preds.append(pred)
            y = sc["yaw_rate_rmse"]
            say(f"  fold {i + 1}/{len(logs)} held out {log.name} ({len(pred.t)} ticks): "
                f"yaw-rate RMSE model {y['model']:.4f}, best kinematic "
                f"{y['best_kinematic']:.4f} ({fit.kinematic.best}), differential drive "
                f"{y['differential_drive']:.4f} rad/s ({fit.law}, τ = "
                f"{fit.parameters['tread_lag'].value:.3f} s)")
        out.append(CrossValidation(terrain=logs[0].terrain or "?", folds=folds, fits=fits,
                                   predictions=preds, current_driven=cur))
    return out


def inner_predictions(vehicle: Vehicle, grids: dict[tuple, Samples], logs: list[DriveLog],
                      train: list[int], *, lag: float | None = None,
                      window: float = DEFAULT_WINDOW) -> dict[int, Prediction]:
    """An inner leave-one-run-out over the runs ``train`` of ``logs``: for each run ``j``,
    the slip model fitted on the others (:func:`fit_laws` on ``grids``, not polished, so the
    inner fits cost no simulation but the replay of ``j``; contact law and dig length chosen
    there; the tread lag ``lag`` as given, s) replays every tick of ``j`` (:func:`predict`,
    the physics alone). Keys: the indices ``j``. What :func:`stack_weight` and the residual
    (:func:`skidsteer.logs.kinematic.fit_residual`) are fitted on: predictions of runs the
    physics did not see."""
    out = {}
    for j in train:
        f = fit_laws(vehicle, grids, train=[i for i in train if i != j], lag=lag)
        out[j] = predict(f.vehicle, logs[j], window=window)
    return out


def stack_weight(vehicle: Vehicle, logs: list[DriveLog], train: list[int], kinematic: str,
                 inner: dict[int, Prediction]) -> tuple[float, dict]:
    """The weight ``w`` (1) of the stacked predictor ``w ψ̇_model + (1 − w) ψ̇_kin``, with
    ``ψ̇_kin`` the baseline named ``kinematic`` (the fold's ``best_kinematic``), from an inner
    leave-one-run-out over the runs ``train`` of ``logs`` (Breiman, "Stacked regressions",
    Machine Learning 24(1), 1996: the combination weights are fitted on predictions of data
    each predictor was not fitted to, and kept in [0, 1]).

    ``inner`` holds, for each run ``j`` of ``train``, the physics' prediction of ``j`` by a
    model fitted on the others (:func:`inner_predictions`); the baseline ``kinematic`` is
    fitted on the same others. ``w`` minimises the squared yaw-rate error of the combination
    over all those held-out ticks: ``w = Σ (p − k)(y − k) / Σ (p − k)²`` (p, k the two
    predictions, y the gyro, rad/s), clipped to [0, 1]. Returns ``(w, inner)``, ``inner``
    the pooled inner held-out RMSEs (rad/s) of ``model``, ``kinematic`` and ``stacked``.
    With fewer than two runs, ``w = 1`` (the model alone)."""
    if len(train) < 2:
        return 1.0, {}
    track = vehicle.geometry.track
    p_all, k_all, y_all = [], [], []
    for j in train:
        kin = fit_one(kinematic, [logs[i] for i in train if i != j], track)
        p_all.append(inner[j].model)
        k_all.append(kin.predict(logs[j], track))
        y_all.append(inner[j].wz)
    p, k, y = (np.concatenate(a) for a in (p_all, k_all, y_all))
    w = combination_weight(p, k, y)
    return w, {"model": rmse(p, y), "kinematic": rmse(k, y),
               "stacked": rmse(w * p + (1 - w) * k, y)}


def fit_extras(vehicle: Vehicle, grids: dict[tuple, Samples], logs: list[DriveLog],
               train: list[int], kinematic: KinematicFit, fitted: Vehicle, *,
               lag: float | None = None, window: float = DEFAULT_WINDOW) -> None:
    """Fit the predictors built on the physics into ``kinematic`` (fitted on the runs
    ``train`` of ``logs``): the stacked predictor's weight (:func:`stack_weight`, on the
    physics' out-of-sample predictions of those runs, :func:`inner_predictions`) and the
    residual (:func:`skidsteer.logs.kinematic.fit_residual`, its κ and ``v̄`` through
    ``chi_turn``'s fitted lag) on the predictions of ``fitted``, the vehicle fitted on all
    of ``train``, replayed on each of them.

    The residual learns the error of the physics it will be applied to. The inner
    leave-one-run-out physics is fitted on one run fewer, and where a terrain has few runs
    of a kind (ICE: 3 spins in 8 runs) it is worse on that kind than ``fitted``: a
    correction learnt on it over-corrects ``fitted`` (ICE pooled 1.78 times
    ``best_kinematic``, docs/notes/2026-12-24-drive-log-predictors.md). The physics has
    four parameters over thousands of ticks, so its in-sample predictions are nearly its
    out-of-sample ones; whether the residual carries to other runs is judged by
    ``fit_residual``'s own leave-one-run-out."""
    inner = (inner_predictions(vehicle, grids, logs, train, lag=lag, window=window)
             if len(train) >= 2 else {})
    kinematic.stack_weight, kinematic.stack_inner_rmse = stack_weight(
        vehicle, logs, train, kinematic.best, inner)
    kinematic.residual = fit_residual(
        [(logs[j], predict(fitted, logs[j], window=window).model) for j in train],
        vehicle.geometry.track, kinematic.baselines["chi_turn"].params["lag_s"])


def combination_weight(p: np.ndarray, k: np.ndarray, y: np.ndarray) -> float:
    """``w`` in [0, 1] minimising ``Σ (w p + (1 − w) k − y)²``: ``Σ (p − k)(y − k) / Σ (p −
    k)²``, clipped (the quadratic's minimum on the interval); 1 where ``p = k``."""
    dp = np.asarray(p, float) - np.asarray(k, float)
    den = float(dp @ dp)
    if den == 0.0:
        return 1.0
    return float(np.clip(dp @ (np.asarray(y, float) - np.asarray(k, float)) / den, 0.0, 1.0))


def stderr_progress(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


__all__ = [
    "DEFAULT_MAX_WINDOWS",
    "DIG_LENGTHS",
    "LAG_GRID",
    "LAWS",
    "RHO_GRID",
    "CrossValidation",
    "Estimate",
    "GridCount",
    "Prediction",
    "Samples",
    "TerrainFit",
    "combination_weight",
    "crossval",
    "crossval_terrains",
    "fit_extras",
    "fit_laws",
    "fit_logs",
    "fit_samples",
    "grid_simulations",
    "inner_predictions",
    "law_label",
    "law_vehicle",
    "predict",
    "simulate_grid",
    "simulate_laws",
    "stack_weight",
    "stderr_progress",
]
