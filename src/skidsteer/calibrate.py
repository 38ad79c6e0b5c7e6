"""Calibration: fit unmeasured vehicle parameters to the measured runs by bounded least squares.

The measured runs (:data:`MEASURED`) each give one scalar (SPEC.md): the straight run's
distance, the curve's marker-circle diameter, the incline's distance. A fit minimises the
relative residuals ``(simulated − measured)/measured`` over the chosen runs with
``scipy.optimize.least_squares`` (trust-region reflective, bounds from :data:`PARAMETERS`),
parameters in ``ln p`` so that each moves in proportion to its size. The Jacobian is taken by
forward differences of 1 % in each parameter; the sensitivities printed are the same log–log
Jacobian ``∂ ln q / ∂ ln p`` at the solution: how many percent a result moves per percent of a
parameter.

The measured coefficients µ and fr are never fitted: the registry holds only what the thesis
did not measure (motor constants, the lateral coefficient, the shear modulus, and the Coulomb
model's drive envelope).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import least_squares

from .scenarios import QUANTITIES, get
from .simulate import SimulationError, simulate
from .vehicle import ParameterError, Vehicle


@dataclass(frozen=True)
class Parameter:
    path: str       # dotted path in the vehicle file
    lower: float
    upper: float
    unit: str
    description: str


PARAMETERS: dict[str, Parameter] = {
    "winding_resistance": Parameter("motor.winding_resistance", 0.1, 20.0, "ohm",
                                    "motor winding resistance"),
    "torque_constant": Parameter("motor.torque_constant", 0.005, 0.1, "N*m/A",
                                 "motor torque / back-EMF constant"),
    "current_limit": Parameter("motor.current_limit", 0.5, 30.0, "A",
                               "controller current clamp per motor"),
    "lateral_friction": Parameter("contact.lateral_friction_coefficient", 0.05, 1.0, "1",
                                  "lateral friction coefficient µ_y"),
    "shear_modulus": Parameter("contact.shear_modulus", 1e-4, 0.2, "m",
                               "shear deformation modulus K"),
    "max_side_torque": Parameter("drive.max_side_torque", 1.0, 30.0, "N*m",
                                 "Coulomb model: side torque limit (envelope stall torque)"),
    "no_load_speed": Parameter("drive.no_load_speed", 0.3, 3.0, "m/s",
                               "Coulomb model: envelope no-load rim speed"),
}

_LOG_STEP = math.log(1.01)  # finite-difference step in ln p: 1 %

MEASURED: dict[str, str] = {
    "straight": "distance",
    "curve": "marker_circle_diameter",
    "incline": "distance",
}
"""Measured run -> the quantity its reference gives."""


def measured_value(run: str) -> float:
    q = MEASURED[run]
    return next(r.measured for r in get(run).references if r.quantity == q)


def simulate_quantity(vehicle: Vehicle, run: str, model: str) -> float:
    """The run's measured quantity as simulated (m)."""
    tr = simulate(vehicle, run, model=model)
    return float(QUANTITIES[MEASURED[run]][1](tr))


def _check(names, runs):
    for n in names:
        if n not in PARAMETERS:
            raise ParameterError(f"--fit: {n!r} is not a calibratable parameter; "
                                 f"choose from {sorted(PARAMETERS)}")
    for r in runs:
        if r not in MEASURED:
            raise ParameterError(f"--on: {r!r} is not a measured run; choose from "
                                 f"{sorted(MEASURED)}")
    if not names or not runs:
        raise ParameterError("calibration needs at least one parameter and one run")
    if len(set(names)) != len(names) or len(set(runs)) != len(runs):
        raise ParameterError("--fit/--on: each name at most once")


@dataclass
class Fit:
    """Result of a calibration."""

    vehicle: Vehicle
    model: str
    names: tuple[str, ...]
    runs: tuple[str, ...]
    values: dict[str, float]
    start: dict[str, float]
    targets: dict[str, float]
    residuals_percent: dict[str, float]
    sensitivity: np.ndarray           # (runs, names): ∂ln q/∂ln p
    at_bound: list[str] = field(default_factory=list)
    evaluations: int = 0
    success: bool = True
    message: str = ""

    def report(self) -> str:
        law = self.vehicle.contact.law if self.model == "slip" else "thesis Coulomb"
        head = (f"calibration of {', '.join(self.names)} on {', '.join(self.runs)} "
                f"(model {self.model}, {law} law), {self.evaluations} simulation sets; "
                f"{self.message}")
        lines = [head, "", f"{'parameter':22s} {'start':>10s} {'fitted':>10s}  unit    bounds"]
        for n in self.names:
            p = PARAMETERS[n]
            flag = "  (at bound)" if n in self.at_bound else ""
            lines.append(f"{n:22s} {self.start[n]:10.4g} {self.values[n]:10.4g}  {p.unit:7s} "
                         f"[{p.lower:g}, {p.upper:g}]{flag}")
        lines += ["", f"{'run':10s} {'target':>9s} {'fitted':>9s} {'error':>8s}"]
        for r in self.runs:
            meas = self.targets[r]
            err = self.residuals_percent[r]
            lines.append(f"{r:10s} {meas:9.3f} {meas * (1 + err / 100):9.3f} {err:+7.2f}%")
        lines += ["", "sensitivity ∂ln(result)/∂ln(parameter) at the fit:",
                  f"{'run':10s} " + " ".join(f"{n:>18s}" for n in self.names)]
        for i, r in enumerate(self.runs):
            lines.append(f"{r:10s} " + " ".join(f"{v:18.3f}" for v in self.sensitivity[i]))
        return "\n".join(lines)


def calibrate(vehicle: Vehicle, names, runs, model: str = "slip", max_evaluations: int = 60,
              progress=None, targets: dict[str, float] | None = None) -> Fit:
    """Fit ``names`` (keys of :data:`PARAMETERS`) to the measured ``runs``.

    ``targets`` replaces the thesis's measured values (``{run: value}``, m), e.g. for a round
    trip on synthetic data. ``progress(evaluation_count, residuals)`` is called after each
    simulation set, if given.
    """
    names, runs = tuple(names), tuple(runs)
    _check(names, runs)
    targets = targets or {}
    params = [PARAMETERS[n] for n in names]
    start = {}
    for n, p in zip(names, params):
        group, key = p.path.split(".")
        table = getattr(vehicle, group)
        if table is None:
            raise ParameterError(f"vehicle {vehicle.name!r} has no [{group}] table for {n}")
        start[n] = float(getattr(table, key))
    lo = np.log([p.lower for p in params])
    hi = np.log([p.upper for p in params])
    x0 = np.clip(np.log([start[n] for n in names]), lo + 1e-9, hi - 1e-9)
    goal = np.array([targets[r] if r in targets else measured_value(r) for r in runs])
    count = [0]

    def with_x(x):
        return vehicle.with_changes(**{p.path: float(math.exp(v)) for p, v in zip(params, x)})

    def resid(x):
        count[0] += 1
        veh = with_x(x)
        try:
            sims = np.array([simulate_quantity(veh, r, model) for r in runs])
        except SimulationError:
            sims = np.full(len(runs), 1e3 * goal.max())  # push the solver away
        res = (sims - goal) / goal
        if progress:
            progress(count[0], res)
        return res

    cache: dict[tuple, np.ndarray] = {}

    def fun(x):
        key = tuple(x)
        if key not in cache:
            cache[key] = resid(x)
        return cache[key]

    def jac(x):
        # forward differences with an absolute 1 % step in ln p (scipy's relative diff_step
        # degenerates at ln p = 0, i.e. p = 1 in SI); 1 % is far above the solver's 1e-6 noise
        f0 = fun(x)
        cols = []
        for j in range(len(x)):
            xp = x.copy()
            step = _LOG_STEP if xp[j] + _LOG_STEP <= hi[j] else -_LOG_STEP
            xp[j] += step
            cols.append((fun(xp) - f0) / step)
        return np.column_stack(cols)

    sol = least_squares(fun, x0, jac=jac, bounds=(lo, hi), method="trf",
                        max_nfev=max_evaluations, xtol=1e-6, ftol=1e-8)
    fitted = with_x(sol.x)
    q = np.array([simulate_quantity(fitted, r, model) for r in runs])
    sens = np.zeros((len(runs), len(names)))
    for j in range(len(names)):
        xp = sol.x.copy()
        xp[j] += _LOG_STEP
        qp = np.array([simulate_quantity(with_x(xp), r, model) for r in runs])
        sens[:, j] = np.log(qp / q) / _LOG_STEP
    at_bound = [n for n, v, a, b in zip(names, sol.x, lo, hi) if v - a < 1e-3 or b - v < 1e-3]
    return Fit(vehicle=fitted, model=model, names=names, runs=runs,
               values={n: float(math.exp(v)) for n, v in zip(names, sol.x)}, start=start,
               targets={r: float(g) for r, g in zip(runs, goal)},
               residuals_percent={r: 100 * float(v) for r, v in zip(runs, (q - goal) / goal)},
               sensitivity=sens, at_bound=at_bound, evaluations=count[0],
               success=bool(sol.success), message=sol.message)
