"""Model vs measured vs thesis: the validation table for the thesis's runs.

For each measured run (``straight``, ``curve``, ``incline``; SPEC.md) and each quantity the
thesis reports, the table holds the robot's measured figure, the thesis's MATLAB and ADAMS
figures, and each of our models' result, with errors in percent against the measured figure.
The listing's own published run (``listing-incline``) is added, compared with its published
MATLAB figure.
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, field

from .predict import (  # noqa: F401  (the predictive mode, re-exported for the CLI and report)
    CALIBRATION_SETS,
    PREDICTION_COLUMNS,
    UNCALIBRATED,
    Prediction,
    fit_names,
    format_predictions,
    prediction_cells,
    predictive,
    uncalibrated,
)
from .scenarios import QUANTITIES, get
from .simulate import MODELS, SimulationError, simulate
from .vehicle import CONTACT_LAWS, ParameterError, Vehicle, pioneer3at

RUNS = ("straight", "curve", "incline", "listing-incline")

# The listing stalls (sign chatter) on the flat runs; a few thousand steps show it.
_LISTING_EVALUATIONS = 20_000

VARIANTS = ("coulomb", "thesis-listing", *(f"slip:{law}" for law in CONTACT_LAWS), "mujoco")
"""Model variants of the table: the thesis's two models, the slip model with each law, and the
MuJoCo multibody backend (shown as not run where the optional ``mujoco`` is not installed)."""


NOT_RUN = "not run"


def variant(vehicle: Vehicle, label: str) -> tuple[Vehicle, str]:
    """(vehicle, model name) for a variant label such as ``"slip:anisotropic"``."""
    model, _, law = label.partition(":")
    if label == "mujoco":
        return vehicle, "mujoco"
    if model not in MODELS or (model == "slip") != bool(law):
        raise ParameterError(f"model variant {label!r}: must be one of {list(VARIANTS)}")
    if law:
        if law not in CONTACT_LAWS:
            raise ParameterError(f"model variant {label!r}: law must be one of {CONTACT_LAWS}")
        vehicle = vehicle.with_changes(**{"contact.law": law})
    return vehicle, model


def run_variants(vehicle: Vehicle, run: str, variants=VARIANTS) -> dict[str, object]:
    """Trajectory (or the SimulationError) of each variant on ``run``."""
    out = {}
    for label in variants:
        veh, model = variant(vehicle, label)
        if model == "mujoco":
            kw = {"backend": "mujoco"}
        elif model == "thesis-listing":
            kw = {"model": model, "max_evaluations": _LISTING_EVALUATIONS}
        else:
            kw = {"model": model}
        try:
            out[label] = simulate(veh, run, **kw)
        except SimulationError as e:
            out[label] = e
        except ImportError as e:
            out[label] = SimulationError(f"{NOT_RUN}: {e}")
    return out


@dataclass
class Row:
    run: str
    quantity: str
    basis: str                      # "measured" or "matlab": what the errors are relative to
    measured: float | None
    matlab: float | None
    adams: float | None
    models: dict[str, float | None] = field(default_factory=dict)
    failures: dict[str, str] = field(default_factory=dict)
    note: str = ""

    def error(self, value: float | None) -> float | None:
        """Percent error of ``value`` against the row's basis figure."""
        ref = self.measured if self.basis == "measured" else self.matlab
        if value is None or ref is None:
            return None
        return 100.0 * (value - ref) / ref


def validation_rows(vehicle: Vehicle | None = None, models=VARIANTS, runs=RUNS,
                    trajectories: dict | None = None) -> list[Row]:
    """Simulate each run with each model variant and collect the table rows.

    ``trajectories``, if given, is filled with ``{run: {variant: Trajectory or error}}``.
    """
    vehicle = vehicle or pioneer3at()
    rows = []
    for run in runs:
        sc = get(run)
        results = run_variants(vehicle, run, models)
        if trajectories is not None:
            trajectories[run] = results
        for ref in sc.references:
            row = Row(run=run, quantity=ref.quantity,
                      basis="measured" if ref.measured is not None else "matlab",
                      measured=ref.measured, matlab=ref.matlab, adams=ref.adams, note=ref.note)
            fn = QUANTITIES[ref.quantity][1]
            for m, res in results.items():
                if isinstance(res, SimulationError):
                    row.models[m] = None
                    row.failures[m] = str(res)
                else:
                    v = fn(res)
                    row.models[m] = v if math.isfinite(v) else None
            rows.append(row)
    return rows


def failure_word(message: str) -> str:
    """``"not run"`` for a backend that is not installed, else ``"stalled"``."""
    return "not run" if message.startswith(NOT_RUN) else "stalled"


def cell(value: float | None, err: float | None) -> str:
    """A table cell: the value to 3 decimals, with its error in percent if given."""
    if value is None:
        return "—"
    return f"{value:.3f}" + (f" ({err:+.1f}%)" if err is not None else "")


def format_table(rows: list[Row]) -> str:
    """Plain-text (Markdown-compatible) table; errors against the measured run."""
    models = list(rows[0].models) if rows else []
    head = ["run", "quantity (m)", "measured", "thesis MATLAB", "thesis ADAMS", *models]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        matlab_err = r.error(r.matlab) if r.basis == "measured" else None
        cells = [r.run, r.quantity, cell(r.measured, None), cell(r.matlab, matlab_err),
                 cell(r.adams, r.error(r.adams))]
        for m in models:
            cells.append(failure_word(r.failures[m]) if m in r.failures else cell(r.models[m],
                                                                 r.error(r.models[m])))
        lines.append("| " + " | ".join(cells) + " |")
    notes = sorted({f"{failure_word(msg)} — {m} on {r.run}: {msg}"
                    for r in rows for m, msg in r.failures.items()})
    if notes:
        lines.append("")
        lines.extend(notes)
    lines.append("")
    lines.append("Errors in percent against the measured figure (listing-incline: against the "
                 "published MATLAB figure).")
    return "\n".join(lines)


def to_json(rows: list[Row], predictions: list[Prediction] | None = None) -> str:
    """Rows (each with its errors) and, if given, the predictive results, as JSON."""
    out = []
    for r in rows:
        d = asdict(r)
        d["errors_percent"] = {"matlab": r.error(r.matlab), "adams": r.error(r.adams),
                               **{m: r.error(v) for m, v in r.models.items()}}
        out.append(d)
    preds = None if predictions is None else [asdict(p) for p in predictions]
    return json.dumps({"rows": out, "predictions": preds}, indent=2)
