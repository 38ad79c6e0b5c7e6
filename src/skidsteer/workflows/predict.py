"""Predictive mode: calibrate the slip model on some measured runs, predict the others.

For every contact law and every calibration set of :data:`CALIBRATION_SETS`, the slip model
starts from the uncalibrated vehicle (:func:`uncalibrated`: no held-out run leaks in through
the preset's calibrated values), fits one parameter per run (:func:`fit_names`) with the
multi-start fit of :func:`skidsteer.workflows.calibrate.calibrate`, and simulates the held-out runs.
Each fitted value carries its 95 % interval from the assumed measurement uncertainty
(:data:`skidsteer.workflows.calibrate.SIGMA`), and each prediction the interval that uncertainty
propagates to (:func:`skidsteer.workflows.calibrate.propagate`), so a prediction error can be read
against what the calibrating runs allow.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from ..vehicle import CONTACT_LAWS, Vehicle, pioneer3at
from .calibrate import MEASURED, SIGMA, calibrate, measured_value, propagate

CALIBRATION_SETS = (("straight", "incline"), ("straight", "curve"), ("curve", "incline"),
                    ("straight",), ("straight", "curve", "incline"))
"""Which measured runs to calibrate on; the others are predicted."""

_MOTOR = ("no_load_speed_motor", "stall_torque")
_LATERAL = {"friction-circle": (), "anisotropic": ("lateral_friction",),
            "shear-displacement": ("lateral_friction",)}
"""The law's lateral parameter, fitted where a turning run is among the calibration runs. For
the shear-displacement law it is µ_y too, with K held at :data:`UNCALIBRATED`'s 1 mm: the
runs do not determine K below about 2 mm (the curve's marker circle moves 1.3 % between
K = 1 mm and 0.1 mm, :data:`skidsteer.workflows.calibrate.PARAMETERS`), and above 4–8 mm the law is on
its spin-in-place branch, so a K fit ends on its lower bound (issue 9, item 5)."""

UNCALIBRATED = {"motor.battery_voltage": 12.0, "motor.torque_constant": 0.023,
                "motor.winding_resistance": 1.0, "contact.shear_modulus": 0.001}
"""Starting values of the unmeasured constants: the nominal 12 V battery and the datasheet
Kt = 0.023 N·m/A (thesis 1.5.1), R = 1 Ω, K = 1 mm (assumed: inside the 0.2–2 mm range that
meets all three runs, below the spin-in-place branch); the lateral coefficient starts at the
measured µ. A constant a calibration set does not fit keeps this value."""


def fit_names(law: str, runs) -> tuple[str, ...]:
    """Parameters fitted on ``runs``: one per run, the motor's no-load speed first (the
    straight run's plateau), then its stall torque, then the law's lateral parameter, which
    only a turning run can determine."""
    names = _MOTOR
    if "curve" in runs:
        names += _LATERAL[law]
    return names[:len(runs)]


def uncalibrated(vehicle: Vehicle) -> Vehicle:
    """The vehicle with every unmeasured constant back at its starting value."""
    return vehicle.with_changes(
        **UNCALIBRATED,
        **{"contact.lateral_friction_coefficient": vehicle.tyre.friction_coefficient})


def _finite(v: float) -> float | None:
    return float(v) if math.isfinite(v) else None


@dataclass
class Prediction:
    """One calibration set of one law: fitted values and the held-out runs' predictions.

    ``interval`` holds each fitted value's 95 % interval ``[low, high]`` (``None`` ends where
    it is undetermined or at a bound), ``correlation`` the fitted parameters' correlation
    matrix (rows in the order of ``fitted``), ``predicted_halfwidth`` each prediction's 95 %
    half-width (m), ``starts``/``starts_at_best`` the local fits run and those that reached
    the kept solution. Errors in percent against the measured figures.
    """

    law: str
    calibrated_on: tuple[str, ...]
    fitted: dict[str, float]
    fit_errors: dict[str, float]
    predicted: dict[str, float]
    predicted_errors: dict[str, float]
    at_bound: list[str]
    interval: dict[str, list[float | None]] = field(default_factory=dict)
    correlation: list[list[float | None]] = field(default_factory=list)
    predicted_halfwidth: dict[str, float | None] = field(default_factory=dict)
    starts: int = 0
    starts_at_best: int = 0


def predictive(vehicle: Vehicle | None = None, laws=CONTACT_LAWS, sets=CALIBRATION_SETS,
               progress=None, **fit_options) -> list[Prediction]:
    """Calibrate the slip model on each set of runs, for each law, and predict the rest.

    ``fit_options`` go to :func:`skidsteer.workflows.calibrate.calibrate` (e.g. ``starts_per_parameter``);
    ``progress(done, total, what)`` is called before each calibration and at the end.
    """
    base = uncalibrated(vehicle or pioneer3at())
    out = []
    total = len(laws) * len(sets)
    for law in laws:
        veh = base.with_changes(**{"contact.law": law})
        for runs in sets:
            if progress:
                progress(len(out), total, f"calibrating {law} on {'+'.join(runs)}")
            fit = calibrate(veh, fit_names(law, runs), runs, model="slip", **fit_options)
            held = [r for r in MEASURED if r not in runs]
            pred = propagate(fit, held)
            out.append(Prediction(
                law=law, calibrated_on=tuple(runs), fitted=fit.values,
                fit_errors=fit.residuals_percent,
                predicted={r: q for r, (q, _) in pred.items()},
                predicted_errors={r: 100 * (q - measured_value(r)) / measured_value(r)
                                  for r, (q, _) in pred.items()},
                at_bound=fit.at_bound,
                interval={n: [_finite(a), _finite(b)] for n, (a, b) in fit.interval.items()},
                correlation=[[_finite(v) for v in row] for row in fit.correlation],
                predicted_halfwidth={r: _finite(h) for r, (_, h) in pred.items()},
                starts=fit.local_fits, starts_at_best=fit.starts_at_best))
    if progress:
        progress(total, total, "predictions done")
    return out


PREDICTION_COLUMNS = ("law", "calibrated on", "fitted [95% interval]", "fit error",
                      "predicted (error) ± 95%")


def _fitted_cell(p: Prediction, name: str, value: float) -> str:
    if name in p.at_bound:
        return f"{name} {value:.4g} (bound)"
    lo, hi = p.interval.get(name, (None, None))
    if lo is None and hi is None:
        return f"{name} {value:.4g}"
    if hi is None:
        return f"{name} {value:.4g} (undetermined)"
    return f"{name} {value:.4g} [{lo:.3g}, {hi:.3g}]"


def prediction_cells(p: Prediction) -> tuple[str, ...]:
    """One prediction as the text of :data:`PREDICTION_COLUMNS`."""
    fitted = ", ".join(_fitted_cell(p, k, v) for k, v in p.fitted.items())
    if p.starts:
        fitted += f" ({p.starts_at_best}/{p.starts} local fits)"
    fit = ", ".join(f"{r} {e:+.1f}%" for r, e in p.fit_errors.items())
    parts = []
    for r, e in p.predicted_errors.items():
        h = p.predicted_halfwidth.get(r)
        parts.append(f"{r} {p.predicted[r]:.3f} m ({e:+.1f}%)"
                     + ("" if h is None else f" ± {h:.3f}"))
    return (p.law, " + ".join(p.calibrated_on), fitted, fit, ", ".join(parts) or "—")


def format_predictions(preds: list[Prediction]) -> str:
    """Markdown table: calibration set, fitted values, fit errors and held-out predictions."""
    lines = ["| " + " | ".join(PREDICTION_COLUMNS) + " |", "|---|---|---|---|---|"]
    lines += ["| " + " | ".join(prediction_cells(p)) + " |" for p in preds]
    lines.append("")
    sigma = ", ".join(f"{r} ±{s:g} m" for r, s in SIGMA.items())
    lines.append(f"Intervals: 95 %, linearised, from the assumed uncertainty of each run ({sigma}; "
                 "skidsteer.workflows.calibrate.SIGMA); (bound): the fit ended on the parameter's bound; "
                 "k/n local fits: how many of the multi-start fits reached the kept solution.")
    return "\n".join(lines)
