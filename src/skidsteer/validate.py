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

from .scenarios import QUANTITIES, get
from .simulate import MODELS, SimulationError, simulate
from .vehicle import Vehicle, pioneer3at

RUNS = ("straight", "curve", "incline", "listing-incline")

# The listing stalls (sign chatter) on the flat runs; a few thousand steps show it.
_LISTING_EVALUATIONS = 20_000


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


def validation_rows(vehicle: Vehicle | None = None, models=tuple(MODELS),
                    runs=RUNS) -> list[Row]:
    """Simulate each run with each model and collect the table rows."""
    vehicle = vehicle or pioneer3at()
    rows = []
    for run in runs:
        sc = get(run)
        results = {}
        for m in models:
            kw = {"max_evaluations": _LISTING_EVALUATIONS} if m == "thesis-listing" else {}
            try:
                results[m] = simulate(vehicle, sc, model=m, **kw)
            except SimulationError as e:
                results[m] = e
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


def _cell(value: float | None, err: float | None) -> str:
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
        cells = [r.run, r.quantity, _cell(r.measured, None), _cell(r.matlab, matlab_err),
                 _cell(r.adams, r.error(r.adams))]
        for m in models:
            cells.append("stalled" if m in r.failures else _cell(r.models[m],
                                                                 r.error(r.models[m])))
        lines.append("| " + " | ".join(cells) + " |")
    notes = sorted({f"{m} on {r.run}: {msg}" for r in rows for m, msg in r.failures.items()})
    if notes:
        lines.append("")
        lines.extend(f"stalled — {n}" for n in notes)
    lines.append("")
    lines.append("Errors in percent against the measured figure (listing-incline: against the "
                 "published MATLAB figure).")
    return "\n".join(lines)


def to_json(rows: list[Row]) -> str:
    """Rows as JSON, each with its errors."""
    out = []
    for r in rows:
        d = asdict(r)
        d["errors_percent"] = {"matlab": r.error(r.matlab), "adams": r.error(r.adams),
                               **{m: r.error(v) for m, v in r.models.items()}}
        out.append(d)
    return json.dumps(out, indent=2)
