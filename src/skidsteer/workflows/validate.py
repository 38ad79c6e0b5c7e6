"""Model vs measurement: the validation table for the thesis's runs.

For each measured run (``straight``, ``curve``, ``incline``; SPEC.md) and each quantity the
thesis reports, a row holds the target figure with its basis (``measured`` on the robot, or
``inferred`` from a measurement under a stated assumption), the thesis's MATLAB and ADAMS
figures (other models, shown for comparison, not targets) and each of our model variants'
result. Errors in percent are computed only against a measured target, never against an
inferred one. The listing's own published run (``listing-incline``) is added as a
reproduction check: its target is the listing's published MATLAB figure (basis
``published-model``).

Circles are fitted to the steady part of each path (:meth:`skidsteer.Trajectory.circle`);
each circle comes with its RMS fit residual, or with the reason there is none. The curve's
CG-circle row also shows the CG circle the measured marker circle implies with the turning
centre abeam the CG (:func:`skidsteer.metrics.cg_circle_abeam`). See docs/validation.md.
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, field

import numpy as np

from .. import metrics
from ..metrics import MARKER
from ..scenarios import BASES, CIRCLE_POINTS, QUANTITIES, get
from ..simulate import MODELS, SimulationError, simulate
from ..vehicle import CONTACT_LAWS, ParameterError, Vehicle, pioneer3at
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

RUNS = ("straight", "curve", "incline", "listing-incline")

LISTING = {"model": "thesis-listing", "backend": "compiled", "method": "ode45",
           "max_evaluations": 20_000_000}
"""How the listing runs: as MATLAB/Octave ran it, GNU Octave's ode45 rules (which step through
the printed code's sign chatter on the flat runs, about 8 million evaluations, seconds
compiled), on the compiled backend. Without numba it is not run, and the table says what to
install: the scipy backend would stop at its evaluation cap on the flat runs after minutes,
and print "stalled" with advice that no command-line option takes."""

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
            kw = dict(LISTING)
        else:
            kw = {"model": model}
        try:
            out[label] = simulate(veh, run, **kw)
        except SimulationError as e:
            out[label] = e
        except ImportError as e:
            why = (f"the listing runs under Octave's ode45 rules on the compiled backend ({e})"
                   if model == "thesis-listing" else str(e))
            out[label] = SimulationError(f"{NOT_RUN}: {why}")
    return out


@dataclass
class Row:
    """One target: a quantity of a run, its target figure and every variant's result.

    Attributes
    ----------
    run, quantity : str
        Scenario name and :data:`~skidsteer.scenarios.QUANTITIES` key.
    basis : str
        What ``target`` is: ``"measured"``, ``"inferred"`` or ``"published-model"``
        (:data:`~skidsteer.scenarios.BASES`).
    target : float or None
        The figure compared against, m.
    matlab, adams : float or None
        The thesis's MATLAB and ADAMS figures, m (other models, not targets).
    models : dict
        ``{variant: value}`` in m; None where the variant failed or gives no circle.
    failures : dict
        ``{variant: message}`` of the variants that did not run through.
    note, source : str
        Remarks on the figures; where the target comes from.
    implied : dict
        Other figures of the same quantity inferred from the run's measurements,
        ``{how: value}`` (m), e.g. the CG circle with the turning centre abeam the CG.
    residuals : dict
        Circle rows: ``{variant: RMS radial residual of the fit}``, m (None where no circle).
    windows : dict
        Circle rows: ``{variant: start of the fitted (steady) window}``, s.
    centres : dict
        Circle rows: ``{variant: [x, y]}``, the turning centre relative to the CG in body
        axes, m (None where no circle).
    no_circle : dict
        Circle rows: ``{variant: why its path gives no circle}``.
    """

    run: str
    quantity: str
    basis: str
    target: float | None
    matlab: float | None
    adams: float | None
    models: dict[str, float | None] = field(default_factory=dict)
    failures: dict[str, str] = field(default_factory=dict)
    note: str = ""
    source: str = ""
    implied: dict[str, float] = field(default_factory=dict)
    residuals: dict[str, float | None] = field(default_factory=dict)
    windows: dict[str, float] = field(default_factory=dict)
    centres: dict[str, list[float] | None] = field(default_factory=dict)
    no_circle: dict[str, str] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.basis not in BASES:
            raise ParameterError(f"row basis = {self.basis!r}: must be one of {list(BASES)}")

    def error(self, value: float | None) -> float | None:
        """Percent error of ``value`` against the target; None against an inferred target
        (an inference is not a measurement to be wrong against)."""
        if self.basis == "inferred" or value is None or self.target is None:
            return None
        return 100.0 * (value - self.target) / self.target

    def thesis_error(self, which: str) -> float | None:
        """Percent error of the thesis's ``"matlab"`` or ``"adams"`` figure against a
        measured target; None otherwise (against an inference, or where the figure is the
        target itself)."""
        return self.error(getattr(self, which)) if self.basis == "measured" else None


_SOURCES = {"measured": "measured on the robot",
            "published-model": "the listing's published MATLAB figure (thesis appendix A)"}


def validation_rows(vehicle: Vehicle | None = None, models=VARIANTS, runs=RUNS,
                    trajectories: dict | None = None, progress=None) -> list[Row]:
    """Simulate each run with each model variant and collect the table rows.

    Each of a run's references gives one row whose target is its measured figure, else its
    inferred one, else its published-model figure (:attr:`Reference.basis`). Circle
    quantities are fitted to the steady part of each path (:meth:`Trajectory.circle`); a
    variant whose path is no circle there has value None and its reason in ``no_circle``.

    ``trajectories``, if given, is filled with ``{run: {variant: Trajectory or error}}``;
    ``progress(done, total, what)``, if given, is called before each stage and at the end;
    where the listing runs compiled, its first stage is compiling its kernels (numba, tens of
    seconds on an empty cache, a second from the disk cache), so that the count does not sit
    at its first step while numba works.
    """
    import importlib.util

    vehicle = vehicle or pioneer3at()
    rows = []
    compile_first = ("thesis-listing" in models
                     and importlib.util.find_spec("numba") is not None)
    total = len(runs) + compile_first
    if compile_first:
        if progress:
            progress(0, total, "compiling the listing's kernels (numba; cached after the "
                     "first time)")
        from ..backends.compiled import precompile

        precompile({LISTING["model"]: (LISTING["method"],)})
    for k, run in enumerate(runs, start=int(compile_first)):
        if progress:
            progress(k, total, f"simulating {run} ({len(models)} models)")
        sc = get(run)
        results = run_variants(vehicle, run, models)
        if trajectories is not None:
            trajectories[run] = results
        for ref in sc.references:
            if ref.basis is None:
                continue
            row = Row(run=run, quantity=ref.quantity, basis=ref.basis, target=ref.target,
                      matlab=ref.matlab, adams=ref.adams, note=ref.note,
                      source=ref.inference or _SOURCES[ref.basis],
                      implied=implied_figures(sc.references, ref.quantity))
            for m, res in results.items():
                if isinstance(res, SimulationError):
                    row.models[m] = None
                    row.failures[m] = str(res)
                elif ref.quantity in CIRCLE_POINTS:
                    c = res.circle(CIRCLE_POINTS[ref.quantity])
                    row.models[m] = c.diameter
                    row.windows[m] = c.t_from
                    if c.reason:  # no circle: no figure of one either, the reason says why
                        row.no_circle[m] = c.reason
                        row.residuals[m] = row.centres[m] = None
                    else:
                        row.residuals[m] = c.residual
                        row.centres[m] = [float(v) for v in c.centre_body]
                else:
                    v = QUANTITIES[ref.quantity][1](res)
                    row.models[m] = v if math.isfinite(v) else None
            rows.append(row)
    if progress:
        progress(total, total, "validation runs done")
    return rows


ABEAM = "measured marker circle, turning centre abeam the CG"


def implied_figures(references, quantity: str) -> dict[str, float]:
    """Figures of ``quantity`` that a run's measurements imply, ``{how: value}`` (m).

    The CG circle of a run with a measured marker circle: with the turning centre abeam the
    CG, ``D_cg = 2 √((D_m/2)² − d²)`` (:func:`skidsteer.metrics.cg_circle_abeam`, d the
    marker's 0.23 m offset). Empty for every other quantity.
    """
    if quantity != "cg_circle_diameter":
        return {}
    marker = next((r.measured for r in references
                   if r.quantity == "marker_circle_diameter" and r.measured is not None), None)
    if marker is None:
        return {}
    return {ABEAM: metrics.cg_circle_abeam(marker, MARKER[0])}


def failure_word(message: str) -> str:
    """``"not run"`` for a backend that is not installed, else ``"stalled"``."""
    return "not run" if message.startswith(NOT_RUN) else "stalled"


def cell(value: float | None, err: float | None) -> str:
    """A table cell: the value to 3 decimals, with its error in percent if given."""
    if value is None:
        return "—"
    return f"{value:.3f}" + (f" ({err:+.1f}%)" if err is not None else "")


def target_cell(row: Row) -> str:
    """The target, and any figure the measurements imply beside it (e.g. ``0.320; centre
    abeam the CG 0.630``)."""
    text = cell(row.target, None)
    for how, v in row.implied.items():
        text += f"; {'centre abeam the CG' if how == ABEAM else how} {v:.3f}"
    return text


def model_cell(row: Row, variant: str) -> str:
    """A variant's cell: value (error in percent where the target is not inferred), the
    circle fit's RMS residual, or why there is no figure (``stalled``, ``not run``,
    ``no circle``)."""
    if variant in row.failures:
        return failure_word(row.failures[variant])
    if variant in row.no_circle:
        return "no circle"
    value = row.models[variant]
    text = cell(value, row.error(value))
    res = row.residuals.get(variant)
    if value is not None and res is not None:
        text += f" rms {1000 * res:.2g} mm"
    return text


BASIS_NOTE = ("Basis: measured = measured on the robot, errors in percent against it; inferred = "
              "derived from a measurement under an assumption, no errors computed against it; "
              "published-model = the listing's own published MATLAB figure, the percentage a "
              "reproduction check. Thesis MATLAB and ADAMS are other models, shown for "
              "comparison (their errors against measured targets only). Circles: fitted to the "
              "steady part of the path (from where the point's body-axis velocity and the yaw "
              f"rate stay within {100 * metrics.STEADY_TOLERANCE:g}% of their final values), "
              "with the RMS radial residual of the fit; no circle where the steady part turns "
              f"less than {math.degrees(metrics.MIN_TURN):.0f}° or the residual exceeds "
              f"{100 * metrics.MAX_RELATIVE_RESIDUAL:g}% of the radius. docs/validation.md.")


def row_notes(rows: list[Row]) -> list[str]:
    """Sorted one-line notes: where each target comes from, why a variant gives no circle,
    and each failure."""
    notes = {f"{r.run}, {r.quantity} ({r.basis}): {r.source}" + (
        f"; {r.note}" if r.note else "") for r in rows}
    notes |= {f"{r.run}, {r.quantity}: {how}: {v:.3f} m (inferred, not a target)"
              for r in rows for how, v in r.implied.items()}
    notes |= {f"no circle — {m} on {r.run}, {r.quantity}: {why}"
              for r in rows for m, why in r.no_circle.items()}
    notes |= {f"{failure_word(msg)} — {m} on {r.run}: {msg}"
              for r in rows for m, msg in r.failures.items()}
    return sorted(notes)


TABLE_HEAD = ("run", "quantity (m)", "target", "basis", "thesis MATLAB", "thesis ADAMS")


def format_table(rows: list[Row]) -> str:
    """Plain-text (Markdown-compatible) table with its notes; :data:`BASIS_NOTE` explains it."""
    models = list(rows[0].models) if rows else []
    head = [*TABLE_HEAD, *models]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        cells = [r.run, r.quantity, target_cell(r), r.basis,
                 cell(r.matlab, r.thesis_error("matlab")),
                 cell(r.adams, r.thesis_error("adams")),
                 *(model_cell(r, m) for m in models)]
        lines.append("| " + " | ".join(cells) + " |")
    lines += ["", *row_notes(rows), "", BASIS_NOTE]
    return "\n".join(lines)


def to_json(rows: list[Row], predictions: list[Prediction] | None = None) -> str:
    """Rows (each with its basis, errors and circle residuals), the circle-fit rule and, if
    given, the predictive results, as JSON. ``errors_percent`` is null throughout a row whose
    target is inferred."""
    out = []
    for r in rows:
        d = asdict(r)
        d["errors_percent"] = {"matlab": r.thesis_error("matlab"),
                               "adams": r.thesis_error("adams"),
                               **{m: r.error(v) for m, v in r.models.items()}}
        out.append(d)
    rule = {"steady_tolerance": metrics.STEADY_TOLERANCE,
            "min_turn_deg": math.degrees(metrics.MIN_TURN),
            "max_relative_residual": metrics.MAX_RELATIVE_RESIDUAL}
    preds = None if predictions is None else [asdict(p) for p in predictions]
    return json.dumps({"rows": out, "circle_fit": rule, "predictions": preds}, indent=2)


THESIS_MODELS = {"matlab": "thesis MATLAB", "adams": "thesis ADAMS"}
"""The thesis's own models, by :class:`Row` attribute, as labelled in tables and figures."""

OFF_SCALE = 0.5
"""In :func:`figure`, a result more than 50 % from its target (and from any figure the
measurements imply beside it) is drawn as an arrowhead at the panel's edge with its value written beside it, so that one far-off model (the listing's 0 m on
the lab floor) does not squeeze the others into a corner."""


def figure(rows: list[Row], path=None):
    """Measured against simulated: one panel per row (a run's quantity), one dot per model.

    Each panel has a line per model variant and per thesis model (MATLAB, ADAMS), the dot at
    its result (m) in the model's fixed colour (:func:`skidsteer.views.plots.colour_of`), with its
    error in percent where the target allows one (:meth:`Row.error`); a variant with no figure
    says why (``stalled``, ``not run``, ``no circle``) at the left edge, and one more than
    :data:`OFF_SCALE` from the target (and from the implied figures) is an arrowhead at the edge
    with its value. The target is a
    vertical line styled by its basis (:func:`skidsteer.views.plots.target_style`: measured solid
    black, inferred dashed grey, published-model dotted); a figure the measurements imply beside
    it (:attr:`Row.implied`) is dash-dotted grey and named in the panel's title.

    Parameters
    ----------
    rows : list of Row
        From :func:`validation_rows`.
    path : str or path-like, optional
        Where to save it (:func:`skidsteer.views.plots.save_figure`); the figure is closed then.

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib.pyplot as plt

    from ..views import plots

    ncol = 2 if len(rows) > 1 else 1
    nrow = max(1, math.ceil(len(rows) / ncol))
    n_models = max((len(r.models) for r in rows), default=0) + len(THESIS_MODELS)
    fig, axes = plt.subplots(nrow, ncol, figsize=(6.2 * ncol, 0.9 + nrow * (0.32 * n_models
                                                                              + 0.9)),
                             layout="constrained", squeeze=False)
    for ax in axes.ravel()[len(rows):]:
        fig.delaxes(ax)  # no empty panels
    basis_handles = {}
    for ax, r in zip(axes.ravel(), rows):
        entries = [(THESIS_MODELS[k], getattr(r, k), r.thesis_error(k), "not in the thesis")
                   for k in THESIS_MODELS]
        for m, v in r.models.items():
            why = (failure_word(r.failures[m]) if m in r.failures
                   else "no circle" if m in r.no_circle else None)
            entries.append((m, v, r.error(v), why))
        refs = [v for v in (r.target, *r.implied.values()) if v is not None]

        def on_scale(v, refs=refs):
            return not refs or any(abs(v - x) <= OFF_SCALE * abs(x) for x in refs)

        xs = [v for _, v, _, _ in entries if v is not None and on_scale(v)]
        xs += refs
        lo, hi = (min(xs), max(xs)) if xs else (0.0, 1.0)
        pad = max(0.08 * (hi - lo), 0.02 * max(abs(hi), 1e-3))
        x_left, x_right = lo - pad, hi + 3.5 * pad  # room on the right for the percentages
        ys = np.arange(len(entries))[::-1]
        for y, (label, v, err, why) in zip(ys, entries):
            if v is None:
                ax.text(x_left + 0.2 * pad, y, why or "—", va="center", ha="left",
                        fontsize=8, color="0.35", style="italic")
                continue
            text = f"{err:+.1f} %" if err is not None else ""
            if on_scale(v):
                ax.plot([v], [y], "o", ms=7, color=plots.colour_of(label), label=label,
                        zorder=3)
                if text:
                    ax.annotate(text, (v, y), xytext=(6, 0), textcoords="offset points",
                                va="center", fontsize=8)
                continue
            # off the scale: an arrowhead at the edge, the value beside it
            left = v < lo
            x = x_left + 0.3 * pad if left else x_right - 0.3 * pad
            ax.plot([x], [y], "<" if left else ">", ms=8, color=plots.colour_of(label),
                    label=label, zorder=3)
            ax.annotate(f"{v:.3f} m" + (f" ({text})" if text else ""), (x, y),
                        xytext=(8, 0) if left else (-8, 0), textcoords="offset points",
                        va="center", ha="left" if left else "right", fontsize=8)
        if r.target is not None:
            h = ax.axvline(r.target, **plots.target_style(r.basis), zorder=2)
            basis_handles.setdefault(r.basis, h)
        for v in r.implied.values():
            h = ax.axvline(v, **{**plots.target_style("inferred"), "ls": "-."}, zorder=2)
            basis_handles.setdefault("implied", h)
        ax.set_yticks(ys, [e[0] for e in entries], fontsize=8)
        ax.set_ylim(-0.7, len(entries) - 0.3)
        ax.set_xlim(x_left, x_right)
        ax.set_xlabel(QUANTITIES[r.quantity][0], fontsize=9)
        ax.set_ylabel("model")
        title = f"{r.run}: {r.basis} {r.target:.2f} m" if r.target is not None else r.run
        title += "".join(f"; {'centre abeam the CG' if how == ABEAM else how} {v:.2f} m"
                         for how, v in r.implied.items())
        ax.set_title(title, fontsize=10)
        ax.grid(True, axis="x", alpha=0.3)
    names = {"measured": "target: measured on the robot",
             "inferred": "target: inferred from a measurement (no % error)",
             "published-model": "target: the listing's published figure (reproduction)",
             "implied": "also implied by the measurement (not a target)"}
    if basis_handles:
        fig.legend(list(basis_handles.values()), [names[b] for b in basis_handles],
                   loc="outside lower center", ncol=len(basis_handles), fontsize=8,
                   frameon=False)
    if path is not None:
        plots.save_figure(fig, path)
        plt.close(fig)
    return fig

