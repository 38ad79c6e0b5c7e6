"""Calibration: fit unmeasured vehicle parameters to the measured runs by bounded least squares.

The measured runs (:data:`MEASURED`) each give one scalar (SPEC.md): the straight run's
distance, the curve's marker-circle diameter, the incline's distance. So at most as many
parameters as runs can be fitted, and only combinations the runs actually determine.

**Identifiable coordinates.** On the voltage limit a DC drive's side torque is the line
``τ = τ_s (1 − v/v₀)`` in the rim speed ``v`` (:func:`skidsteer.physics.drive.motor_side_torque`), with
the no-load rim speed ``v₀ = V r/(Kt G)`` and the stall side torque ``τ_s = n Kt G V/R``. The
straight and incline runs end on speed plateaus where that line meets the load, so they
determine ``v₀`` and ``τ_s`` and nothing else of ``V``, ``Kt``, ``R`` (fitting ``Kt`` and ``R``
at a fixed ``V`` fits the same two numbers in disguise, and blames ``Kt`` for what is the
voltage). The motor is therefore fitted as :data:`PARAMETERS` ``no_load_speed_motor`` and
``stall_torque`` with the datasheet ``Kt`` (0.023 N·m/A, thesis 1.5.1), gear ratio and wheel
radius held: ``v₀`` sets the effective voltage ``V = v₀ Kt G/r``, then ``τ_s`` sets
``R = n Kt G V/τ_s``. Gear efficiency and motor friction enter the plateaus only through the
same line (``drive.motor_side_torque``, Notes), so they are left at their file values unless
named.

**Objective.** Residuals ``(simulated − measured)/σ`` per run, with the measurement
uncertainty ``σ`` of :data:`SIGMA` (assumed, see there), minimised by
``scipy.optimize.least_squares`` (trust-region reflective) in ``x = ln p`` within the bounds of
:data:`PARAMETERS`. The Jacobian is taken by forward differences of 1 % in each ``p``
(:data:`_LOG_STEP`, far above the integrator's noise).

**Multi-start.** Each fit starts from the vehicle's own values and from every point of a
log-spaced grid over each parameter's bounds (``starts_per_parameter`` points, the centres of
equal intervals in ``ln p``). All starts are screened by one simulation set; local fits run
from the ``local_fits`` best, and the best result is kept. :attr:`Fit.starts_at_best` counts
the local fits that ended within 1 % of it in every parameter. (The shear-displacement law
needs this: above K ≈ 4–8 mm the robot spins in place and the runs barely depend on K, so a
fit started there stalls; K = 0.2–2 mm meets all three runs.)

**Confidence intervals.** Linearised at the fit: with ``J = ∂r/∂x`` the covariance of ``x`` is
``(JᵀJ)⁻¹`` (σ taken as known, not rescaled by the residual: with as many runs as parameters
the residual is zero and says nothing about the noise). Each interval is
``p · exp(±1.96 √C_jj)`` (95 %, asymmetric in ``p``), the correlation ``C_jk/√(C_jj C_kk)``.
A parameter at its bound has no such interval: it is flagged, not hidden.

The measured coefficients µ and fr are never fitted: the registry holds only what the thesis
did not measure.
"""

from __future__ import annotations

import functools
import itertools
import math
import os
import re
import tomllib
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ..backends import ODE_BACKENDS
from ..scenarios import QUANTITIES, get
from ..scenarios import load as load_scenario
from ..simulate import SimulationError, simulate
from ..vehicle import ParameterError, Vehicle, atomic_write_text, from_dict, read_text, read_toml


def _field(path: str) -> tuple[Callable, Callable]:
    group, key = path.split(".")

    def value(vehicle: Vehicle) -> float:
        table = getattr(vehicle, group)
        if table is None:
            raise ParameterError(f"vehicle {vehicle.name!r} has no [{group}] table for {path}")
        return float(getattr(table, key))

    return value, lambda vehicle, v: {path: v}


def _motor(vehicle: Vehicle):
    if vehicle.motor is None:
        raise ParameterError(f"vehicle {vehicle.name!r} has no [motor] table to calibrate")
    return vehicle.motor


def _v0(vehicle: Vehicle) -> float:
    mo = _motor(vehicle)
    return mo.battery_voltage * vehicle.geometry.wheel_radius / (mo.torque_constant *
                                                                 mo.gear_ratio)


def _set_v0(vehicle: Vehicle, v0: float) -> dict[str, float]:
    mo = _motor(vehicle)
    return {"motor.battery_voltage": v0 * mo.torque_constant * mo.gear_ratio
            / vehicle.geometry.wheel_radius}


def _stall(vehicle: Vehicle) -> float:
    mo = _motor(vehicle)
    return (mo.motors_per_side * mo.torque_constant * mo.gear_ratio * mo.battery_voltage
            / mo.winding_resistance)


def _set_stall(vehicle: Vehicle, tau: float) -> dict[str, float]:
    mo = _motor(vehicle)
    return {"motor.winding_resistance": mo.motors_per_side * mo.torque_constant
            * mo.gear_ratio * mo.battery_voltage / tau}


@dataclass(frozen=True)
class Parameter:
    """A calibratable quantity.

    Attributes
    ----------
    path : str
        The vehicle-file key the value is written to (for ``no_load_speed_motor`` and
        ``stall_torque``: the key they set, through their formula).
    lower, upper : float
        Bounds, in ``unit``; the fit works in ``ln p`` between them.
    unit, description : str
    value : callable
        ``value(vehicle) -> float``: the quantity in the vehicle.
    changes : callable
        ``changes(vehicle, v) -> {path: value}``: the vehicle fields that give it ``v``.
    """

    path: str
    lower: float
    upper: float
    unit: str
    description: str
    value: Callable[[Vehicle], float]
    changes: Callable[[Vehicle, float], dict[str, float]]


def _direct(path, lower, upper, unit, description) -> Parameter:
    return Parameter(path, lower, upper, unit, description, *_field(path))


PARAMETERS: dict[str, Parameter] = {
    "no_load_speed_motor": Parameter(
        "motor.battery_voltage", 0.3, 3.0, "m/s",
        "slip model: no-load rim speed V r/(Kt G); sets the effective voltage V", _v0, _set_v0),
    "stall_torque": Parameter(
        "motor.winding_resistance", 2.0, 100.0, "N*m",
        "slip model: stall side torque n Kt G V/R before losses; sets R", _stall, _set_stall),
    "gear_efficiency": _direct("motor.gear_efficiency", 0.3, 1.0, "1", "gear efficiency η"),
    "friction_torque": _direct("motor.friction_torque", 1e-5, 0.05, "N*m",
                               "Coulomb friction torque at each motor shaft"),
    "current_limit": _direct("motor.current_limit", 0.5, 30.0, "A",
                             "controller current clamp per motor"),
    "lateral_friction": _direct("contact.lateral_friction_coefficient", 0.2, 1.5, "1",
                                "lateral friction coefficient µ_y (rubber on a floor)"),
    "shear_modulus": _direct("contact.shear_modulus", 1e-3, 0.2, "m",
                             "shear deformation modulus K (below 1 mm the law is within "
                             "1.3 % of its Coulomb limit on the curve: 0.768 m at 1 mm, 0.777 "
                             "m at 0.1 mm, so the runs no longer determine K)"),
    "max_side_torque": _direct("drive.max_side_torque", 1.0, 30.0, "N*m",
                               "Coulomb model: side torque limit (envelope stall torque)"),
    "no_load_speed": _direct("drive.no_load_speed", 0.3, 3.0, "m/s",
                             "Coulomb model: envelope no-load rim speed"),
}
"""Calibratable parameters, in the order they are applied (``no_load_speed_motor`` sets V
before ``stall_torque`` sets R from it)."""

_LOG_STEP = math.log(1.01)  # finite-difference step in ln p: 1 %
_Z95 = 1.959964  # two-sided 95 % quantile of the standard normal

MEASURED: dict[str, str] = {
    "straight": "distance",
    "curve": "marker_circle_diameter",
    "incline": "distance",
}
"""Measured run -> the quantity its reference gives."""

SIGMA: dict[str, float] = {"straight": 0.05, "curve": 0.02, "incline": 0.05}
"""Assumed standard uncertainty of each measured figure, m. The thesis reports averages of
repeats without their spread, so these are estimates: the straight and incline distances end
when the 5 s / 4 s command stops, and a 0.05 s timing jitter at the 0.7–0.9 m/s plateau moves
them by about 0.04 m, plus a tape reading of about 1 cm; the marker circle's diameter is read
off a drawn, not quite closed, circle, taken as ±2 cm."""


def is_scenario_file(run: str) -> bool:
    """Whether ``run`` names a scenario TOML file rather than a built-in measured run."""
    return run not in MEASURED and (run.endswith(".toml") or os.path.sep in run)


@functools.lru_cache(maxsize=64)
def _file_run(path: str):
    """(scenario, its measured reference) of a scenario file used as a calibration run."""
    sc = load_scenario(path)
    refs = [r for r in sc.references if r.measured is not None]
    if len(refs) != 1:
        raise ParameterError(
            f"--on: scenario file {path!r} has {len(refs)} measured references; a calibration "
            "run needs exactly one [[reference]] with quantity, measured and sigma")
    if refs[0].sigma is None:
        raise ParameterError(f"--on: scenario file {path!r}: its [[reference]] "
                             f"{refs[0].quantity!r} needs sigma (the measurement's standard "
                             "uncertainty, in the quantity's unit), which weighs the run")
    return sc, refs[0]


def measured_value(run: str) -> float:
    """The measured figure of ``run`` (m): the thesis's for a built-in run, the file's
    ``[[reference]] measured`` for a scenario file."""
    if is_scenario_file(run):
        return float(_file_run(run)[1].measured)
    q = MEASURED[run]
    return next(r.measured for r in get(run).references if r.quantity == q)


def run_sigma(run: str) -> float:
    """The standard uncertainty of ``run``'s figure: :data:`SIGMA`, or the file's ``sigma``."""
    return float(_file_run(run)[1].sigma) if is_scenario_file(run) else SIGMA[run]


BACKENDS = ODE_BACKENDS
"""Backends a calibration simulates on (the model's own equations), each with the model's
default method."""


def simulate_quantity(vehicle: Vehicle, run: str, model: str, backend: str = "scipy") -> float:
    """The run's measured quantity as simulated (m) on ``backend`` (:data:`BACKENDS`)."""
    if backend not in BACKENDS:
        raise ParameterError(f"backend = {backend!r}: calibration runs on one of "
                             f"{list(BACKENDS)}")
    if is_scenario_file(run):
        sc, ref = _file_run(run)
        return float(QUANTITIES[ref.quantity][1](simulate(vehicle, sc, model=model,
                                                          backend=backend)))
    tr = simulate(vehicle, run, model=model, backend=backend)
    return float(QUANTITIES[MEASURED[run]][1](tr))


def with_values(vehicle: Vehicle, values: dict[str, float]) -> Vehicle:
    """``vehicle`` with the calibration parameters ``values`` (keys of :data:`PARAMETERS`)
    applied in registry order."""
    for name, p in PARAMETERS.items():
        if name in values:
            vehicle = vehicle.with_changes(**p.changes(vehicle, float(values[name])))
    return vehicle


def _check(names, runs):
    for n in names:
        if n not in PARAMETERS:
            raise ParameterError(f"--fit: {n!r} is not a calibratable parameter; "
                                 f"choose from {sorted(PARAMETERS)}")
    for r in runs:
        if is_scenario_file(r):
            _file_run(r)  # readable, with one measured reference and its sigma
        elif r not in MEASURED:
            raise ParameterError(f"--on: {r!r} is not a measured run; choose from "
                                 f"{sorted(MEASURED)} or give a scenario TOML file with a "
                                 "measured [[reference]]")
    if not names or not runs:
        raise ParameterError("calibration needs at least one parameter and one run")
    if len(set(names)) != len(names) or len(set(runs)) != len(runs):
        raise ParameterError("--fit/--on: each name at most once")
    if len(names) > len(runs):
        raise ParameterError(
            f"--fit names {len(names)} parameters ({', '.join(names)}) but --on only "
            f"{len(runs)} run(s) ({', '.join(runs)}): each run gives one number, so at most "
            f"{len(runs)} parameter(s) can be determined")


@dataclass
class Fit:
    """Result of a calibration (module docstring for the method).

    Attributes
    ----------
    vehicle : Vehicle
        The fitted vehicle.
    values, start : dict
        Fitted values and the vehicle's own starting values, by parameter name.
    interval : dict
        95 % confidence interval ``(low, high)`` of each value; ``(nan, nan)`` at a bound,
        ``(0, inf)`` where the runs do not determine it (an interval wider than a factor 1e3
        either way).
    correlation : ndarray
        (names, names) correlation matrix of the fitted ``ln p``.
    sigma, targets : dict
        Assumed uncertainty and target figure of each run, m.
    residuals_percent : dict
        ``100 (simulated − target)/target`` per run at the fit.
    sensitivity : ndarray
        (runs, names) log–log Jacobian ``∂ ln q/∂ ln p`` at the fit.
    covariance : ndarray
        (names, names) covariance of the fitted ``ln p``.
    at_bound : list of str
        Parameters that ended on a bound (:func:`_pressed`).
    starts, local_fits, starts_at_best : int
        Starting points screened, local fits run from the best of them, and local fits that
        ended within 1 % of the kept solution.
    chi2 : float
        ``Σ ((simulated − target)/σ)²`` at the fit.
    backend : str
        The backend every simulation of the fit ran on (:func:`calibrate`).
    """

    vehicle: Vehicle
    model: str
    names: tuple[str, ...]
    runs: tuple[str, ...]
    values: dict[str, float]
    start: dict[str, float]
    targets: dict[str, float]
    sigma: dict[str, float]
    residuals_percent: dict[str, float]
    sensitivity: np.ndarray
    covariance: np.ndarray
    interval: dict[str, tuple[float, float]]
    correlation: np.ndarray
    at_bound: list[str] = field(default_factory=list)
    starts: int = 1
    local_fits: int = 1
    starts_at_best: int = 1
    chi2: float = 0.0
    evaluations: int = 0
    success: bool = True
    message: str = ""
    backend: str = "scipy"

    def report(self) -> str:
        """Plain-text summary: values with intervals, run errors, correlations, sensitivity."""
        law = self.vehicle.contact.law if self.model == "slip" else "thesis Coulomb"
        head = (f"calibration of {', '.join(self.names)} on {', '.join(self.runs)} "
                f"(model {self.model}, {law} law), {self.evaluations} simulation sets; "
                f"{self.starts} starts screened, {self.local_fits} local fits, "
                f"{self.starts_at_best} reached the best; {self.message}")
        lines = [head, "", (f"{'parameter':20s} {'start':>9s} {'fitted':>9s} "
                            f"{'95% interval':>21s}  unit   bounds")]
        for n in self.names:
            p = PARAMETERS[n]
            lo, hi = self.interval[n]
            ci = ("at bound" if n in self.at_bound else "undetermined" if math.isinf(hi)
                  else f"[{lo:.4g}, {hi:.4g}]")
            lines.append(f"{n:20s} {self.start[n]:9.4g} {self.values[n]:9.4g} {ci:>21s}  "
                         f"{p.unit:6s} [{p.lower:g}, {p.upper:g}]")
        sets = sorted({PARAMETERS[n].path for n in self.names})
        lines.append("vehicle fields set: " + ", ".join(
            f"{s} = {_field(s)[0](self.vehicle):.5g}" for s in sets))
        lines += ["", f"{'run':10s} {'target':>9s} {'σ':>6s} {'fitted':>9s} {'error':>8s}"]
        for r in self.runs:
            meas = self.targets[r]
            err = self.residuals_percent[r]
            lines.append(f"{r:10s} {meas:9.3f} {self.sigma[r]:6.3f} "
                         f"{meas * (1 + err / 100):9.3f} {err:+7.2f}%")
        lines.append(f"χ² = {self.chi2:.3g} on {len(self.runs) - len(self.names)} degrees of "
                     "freedom (σ assumed per run; intervals are 95 %, linearised)")
        lines += ["", "correlation of the fitted parameters:",
                  f"{'':20s} " + " ".join(f"{n:>20s}" for n in self.names)]
        for i, n in enumerate(self.names):
            lines.append(f"{n:20s} " + " ".join(f"{v:20.3f}" for v in self.correlation[i]))
        lines += ["", "sensitivity ∂ln(result)/∂ln(parameter) at the fit:",
                  f"{'run':10s} " + " ".join(f"{n:>20s}" for n in self.names)]
        for i, r in enumerate(self.runs):
            lines.append(f"{r:10s} " + " ".join(f"{v:20.3f}" for v in self.sensitivity[i]))
        return "\n".join(lines)


def start_grid(names, points: int) -> list[np.ndarray]:
    """Log-spaced starting points: ``points`` per parameter at the centres of equal intervals
    of ``ln p`` between its bounds, every combination; each an array of ``ln p``."""
    axes = []
    for n in names:
        p = PARAMETERS[n]
        lo, hi = math.log(p.lower), math.log(p.upper)
        axes.append(lo + (np.arange(points) + 0.5) / points * (hi - lo))
    return [np.array(c) for c in itertools.product(*axes)]


def covariance_from(jac: np.ndarray) -> np.ndarray:
    """``(JᵀJ)⁻¹`` for a (runs, names) residual Jacobian in units of σ, runs ≥ names. Along a
    direction the runs do not determine (singular value below 1e-9 of the largest) the
    variance is infinite: every parameter taking part in it gets ``inf``."""
    _, s, vt = np.linalg.svd(jac, full_matrices=False)
    ok = s > 1e-9 * max(float(s.max()), 1e-300)
    cov = (vt[ok].T / s[ok] ** 2) @ vt[ok]
    loose = np.any(np.abs(vt[~ok]) > 1e-6, axis=0)
    cov[loose, :] = np.inf
    cov[:, loose] = np.inf
    return cov


def _pressed(j: int, x, lo, hi, jac, res) -> bool:
    """Whether parameter ``j`` ends on a bound: within 0.1 % of it, or within 5 % with the
    cost still falling towards it (the gradient ``Jᵀr`` pointing outwards at an angle to the
    residual of over 0.01 rad: at an interior minimum it is orthogonal). A fit that creeps
    towards an open bound, where the runs stop depending on the parameter, stops short of it
    by the step tolerance; this is the same bound, and is reported."""
    if x[j] - lo[j] < 1e-3 or hi[j] - x[j] < 1e-3:
        return True
    g = float(jac[:, j] @ res)
    size = float(np.linalg.norm(jac[:, j]) * np.linalg.norm(res))
    if size == 0.0 or abs(g) < 0.01 * size:
        return False
    near = math.log(1.05)
    return (x[j] - lo[j] < near and g > 0) or (hi[j] - x[j] < near and g < 0)


def calibrate(vehicle: Vehicle, names, runs, model: str = "slip", max_evaluations: int = 40,
              progress=None, targets: dict[str, float] | None = None,
              sigma: dict[str, float] | None = None, starts_per_parameter: int = 3,
              local_fits: int = 3, xtol: float = 1e-4, backend: str = "scipy") -> Fit:
    """Fit ``names`` (keys of :data:`PARAMETERS`) to the measured ``runs``.

    Parameters
    ----------
    vehicle : Vehicle
        Starting vehicle; everything not named keeps its value.
    names, runs : sequence of str
        Parameters to fit (at most as many as runs) and measured runs: built-in
        (:data:`MEASURED`) or scenario TOML files, each with one ``[[reference]]`` giving
        ``quantity``, ``measured`` and ``sigma``.
    model : str
        ``"slip"`` (default) or ``"coulomb"``.
    max_evaluations : int
        Residual evaluations allowed to each local fit.
    progress : callable, optional
        ``progress(simulation_set_count, residuals)`` after each simulation set, residuals
        relative (simulated/target − 1).
    targets : dict, optional
        ``{run: value}`` (m) replacing the measured figures, e.g. for a synthetic round trip.
    sigma : dict, optional
        ``{run: σ}`` (m) replacing :data:`SIGMA`.
    starts_per_parameter : int
        Grid points per parameter (module docstring); the vehicle's own values are a start too.
    local_fits : int
        Local fits run, from the best screened starts.
    xtol : float
        Step tolerance of each local fit in ``ln p`` (1e-4: 0.01 % of the value, well inside
        any interval the runs allow).
    backend : str
        ``"scipy"`` (default, the reference) or ``"compiled"`` (numba, extra
        ``skidsteer[fast]``): the same model, within 1 mm on every built-in run
        (``tests/test_fast.py``), and a ``slip`` run 20-30× faster
        (``benchmarks/bench_perf.py``).

    Returns
    -------
    Fit
    """
    from scipy.optimize import least_squares

    names, runs = tuple(names), tuple(runs)
    _check(names, runs)
    if starts_per_parameter < 1 or local_fits < 1:
        raise ParameterError("starts_per_parameter and local_fits must be at least 1")
    targets = targets or {}
    sig = {r: float((sigma or {}).get(r, run_sigma(r))) for r in runs}
    params = [PARAMETERS[n] for n in names]
    start = {n: p.value(vehicle) for n, p in zip(names, params)}
    lo = np.log([p.lower for p in params])
    hi = np.log([p.upper for p in params])
    goal = np.array([targets[r] if r in targets else measured_value(r) for r in runs])
    scale = np.array([sig[r] for r in runs])
    count = [0]

    def with_x(x):
        return with_values(vehicle, {n: math.exp(v) for n, v in zip(names, x)})

    def quantities(x):
        count[0] += 1
        try:
            sims = np.array([simulate_quantity(with_x(x), r, model, backend) for r in runs])
        except SimulationError:
            sims = np.full(len(runs), 1e3 * goal.max())  # push the solver away
        # a run that draws no circle (turns too little) is an infinitely wide one: far away
        sims = np.where(np.isfinite(sims), sims, 1e3 * goal.max())
        if progress:
            progress(count[0], sims / goal - 1)
        return sims

    cache: dict[tuple, np.ndarray] = {}

    def sims_at(x):
        key = tuple(np.round(x, 12))
        if key not in cache:
            cache[key] = quantities(x)
        return cache[key]

    def fun(x):
        return (sims_at(x) - goal) / scale

    def jac(x):
        # forward differences with an absolute 1 % step in ln p (scipy's relative diff_step
        # degenerates at ln p = 0, i.e. p = 1 in SI), stepping inwards at the upper bound
        f0 = fun(x)
        cols = []
        for j in range(len(x)):
            xp = x.copy()
            step = _LOG_STEP if xp[j] + _LOG_STEP <= hi[j] else -_LOG_STEP
            xp[j] += step
            cols.append((fun(xp) - f0) / step)
        return np.column_stack(cols)

    inside = 1e-9
    own = np.clip(np.log([start[n] for n in names]), lo + inside, hi - inside)
    candidates = [own, *start_grid(names, starts_per_parameter)]
    screened = sorted(candidates, key=lambda x: float(np.sum(fun(x) ** 2)))
    results = []
    for x0 in screened[:local_fits]:
        sol = least_squares(fun, x0, jac=jac, bounds=(lo, hi), method="trf",
                            max_nfev=max_evaluations, xtol=xtol, ftol=1e-10, gtol=1e-10)
        results.append(sol)
    best = min(results, key=lambda s: float(np.sum(s.fun ** 2)))
    reached = sum(1 for s in results if np.all(np.abs(s.x - best.x) < math.log(1.01)))

    x = best.x
    J = jac(x)
    sims = sims_at(x)
    cov = covariance_from(J)
    sd = np.sqrt(np.diag(cov))
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov / np.outer(sd, sd)
    at_bound = [n for j, n in enumerate(names) if _pressed(j, x, lo, hi, J, best.fun)]
    interval = {}
    for n, v, s in zip(names, x, sd):
        if n in at_bound:
            interval[n] = (math.nan, math.nan)
        elif math.isinf(s) or _Z95 * s > math.log(1e3):
            interval[n] = (0.0, math.inf)  # the runs do not determine it (a factor 1e3 or more)
        else:
            interval[n] = (math.exp(v - _Z95 * s), math.exp(v + _Z95 * s))
    sens = J * (scale / sims)[:, None]  # ∂ln q/∂ln p = (σ/q) ∂r/∂ln p
    return Fit(vehicle=with_x(x), model=model, names=names, runs=runs,
               values={n: float(math.exp(v)) for n, v in zip(names, x)}, start=start,
               targets={r: float(g) for r, g in zip(runs, goal)}, sigma=sig,
               residuals_percent={r: 100 * float(v) for r, v in zip(runs, sims / goal - 1)},
               sensitivity=sens, covariance=cov, interval=interval, correlation=corr,
               at_bound=at_bound, starts=len(candidates), local_fits=len(results),
               starts_at_best=reached, chi2=float(np.sum(best.fun ** 2)),
               evaluations=count[0], success=bool(best.success), message=best.message,
               backend=backend)


def propagate(fit: Fit, runs, model: str | None = None) -> dict[str, tuple[float, float]]:
    """Simulated figure of each of ``runs`` with the fitted vehicle and its 95 % half-width
    from the fit's covariance, ``1.96 √(g C gᵀ)`` with ``g = ∂q/∂ln p`` by 1 % forward
    differences (linearised; ``nan`` where a fitted parameter sits at a bound), simulated on
    the fit's backend."""
    model = model or fit.model
    out = {}
    for r in runs:
        q = simulate_quantity(fit.vehicle, r, model, fit.backend)
        g = np.zeros(len(fit.names))
        for j, n in enumerate(fit.names):
            moved = dict(fit.values)
            moved[n] *= math.exp(_LOG_STEP)
            g[j] = (simulate_quantity(with_values(fit.vehicle, moved), r, model, fit.backend)
                    - q) / _LOG_STEP
        if fit.at_bound:
            out[r] = (q, math.nan)
            continue
        var = float(g @ np.where(np.isinf(fit.covariance), 0.0, fit.covariance) @ g)
        if np.isinf(fit.covariance).any() and np.any(g[np.isinf(np.diag(fit.covariance))]):
            var = math.inf
        out[r] = (q, _Z95 * math.sqrt(max(var, 0.0)))
    return out


PRESET_FITS = (("anisotropic", ("no_load_speed_motor", "stall_torque", "lateral_friction")),)
"""How the preset's calibrated values are fitted, each on all three measured runs: the motor
and µ_y with the anisotropic law (the preset's). The shear-displacement law's K is not
fitted: with that µ_y the law meets the runs for any K below about 2 mm, so a fit ends on
K's lower bound; the preset holds the assumed 1 mm (:mod:`skidsteer.workflows.predict`)."""


def set_toml_values(text: str, changes: dict[str, float]) -> str:
    """``text`` (a vehicle TOML file) with the values of the dotted keys ``changes`` replaced
    in place, comments and layout kept; a key not found is a :class:`ParameterError`."""
    pattern = re.compile(r"^(\s*)([A-Za-z_]+)(\s*=\s*)([^#\n]*?)(\s*)(#.*)?$")
    table, done, out = "", set(), []
    for line in text.splitlines(keepends=True):
        body = line.rstrip("\n")
        head = re.match(r"^\s*\[([A-Za-z_]+)\]\s*(#.*)?$", body)
        if head:
            table = head.group(1)
        m = pattern.match(body)
        key = f"{table}.{m.group(2)}" if m else None
        if key in changes:
            value = f"{changes[key]:.5g}"
            if "." not in value and "e" not in value:
                value += ".0"
            pad = m.group(5)
            if m.group(6):  # keep the comment's column where the new value allows
                pad = " " * max(1, len(m.group(4)) + len(m.group(5)) - len(value))
            body = f"{m.group(1)}{m.group(2)}{m.group(3)}{value}{pad}{m.group(6) or ''}"
            line = body + ("\n" if line.endswith("\n") else "")
            done.add(key)
        out.append(line)
    missing = sorted(set(changes) - done)
    if missing:
        raise ParameterError(f"{missing[0]}: not found in the vehicle file to update")
    return "".join(out)


def refit_preset(path, progress=None) -> list[Fit]:
    """Re-fit the calibrated values of the vehicle file at ``path`` (:data:`PRESET_FITS`) and
    write them into it in place (atomically, comments kept). Returns the fits."""
    original = from_dict(read_toml(path, "vehicle"), source=str(path))
    text = read_text(path, "vehicle file")
    if original.contact is None or original.motor is None:
        raise ParameterError(f"{path}: needs [contact] and [motor] tables to re-fit")
    vehicle, fits, changed = original, [], set()
    for law, names in PRESET_FITS:
        fit = calibrate(vehicle.with_changes(**{"contact.law": law}), names, tuple(MEASURED),
                        progress=progress)
        fits.append(fit)
        vehicle = fit.vehicle.with_changes(**{"contact.law": original.contact.law})
        changed |= {PARAMETERS[n].path for n in names}
    new_text = set_toml_values(text, {k: _field(k)[0](vehicle) for k in sorted(changed)})
    from_dict(tomllib.loads(new_text), source=str(path))  # the file stays valid
    atomic_write_text(path, new_text)
    return fits
