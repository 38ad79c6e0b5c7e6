"""One self-contained HTML page of the validation: tables, figures and the parameters used.

:func:`build_html` turns the validation rows, the trajectories behind them and (optionally) the
predictive results of :mod:`skidsteer.workflows.validate` into a single HTML page: inline CSS, figures
embedded as base64 PNG data URIs, no scripts and no external resources, so the file can be
mailed or archived on its own. :func:`write_report` runs the validation and writes the page
atomically; :func:`add_cli` registers the ``report`` sub-command.
"""

from __future__ import annotations

import argparse
import base64
import html
import io
import os
from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

from .. import __version__
from ..metrics import MARKER
from ..scenarios import QUANTITIES, get
from ..simulate import SimulationError
from ..trajectory import Trajectory
from ..vehicle import (
    Vehicle,
    atomic_write_text,
    check_output,
    dumps,
    load_or_preset,
    pioneer3at,
)
from ..workflows import validate
from ..workflows.calibrate import MEASURED, PARAMETERS
from ..workflows.validate import Prediction, Row, cell

if TYPE_CHECKING:  # matplotlib and skidsteer.views.plots are imported where a figure is drawn, so
    from matplotlib.figure import Figure  # that building the CLI (`skidsteer --help`) is fast

MEASURED_RUNS = tuple(MEASURED)
"""The runs measured on the robot; each gets a path figure and a velocity figure."""

_THINNER = (" Each variant's line is drawn thinner than the one before, so coinciding ones "
            "stay visible.")

_CSS = """
body { font-family: system-ui, sans-serif; max-width: 70rem; margin: 2rem auto; padding: 0 1rem;
       color: #222; line-height: 1.4; }
h1, h2, h3 { line-height: 1.2; }
table { border-collapse: collapse; margin: 1rem 0; font-size: 0.9rem; }
th, td { border: 1px solid #bbb; padding: 0.25rem 0.5rem; text-align: right; vertical-align: top; }
th { background: #eee; }
td.text, th.text { text-align: left; }
td.failed { color: #a00; }
figure { margin: 1.5rem 0; }
figure img { max-width: 100%; height: auto; border: 1px solid #ddd; }
figcaption { font-size: 0.9rem; color: #444; max-width: 60rem; }
pre { background: #f6f6f6; padding: 0.75rem; overflow-x: auto; font-size: 0.85rem; }
p.note, ul.note { font-size: 0.9rem; color: #444; }
"""


# ---- figures ---------------------------------------------------------------------------------

def _png_data_uri(fig: Figure) -> str:
    """The figure as a ``data:image/png;base64,...`` URI."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, bbox_inches="tight")
    return "data:image/png;base64," + base64.b64encode(buf.getvalue()).decode("ascii")


def _styles(labels) -> dict[str, dict]:
    """Line colour (the model's fixed colour, :func:`skidsteer.views.plots.colour_of`) and width
    (:func:`skidsteer.views.plots.widths`: thinner in the order drawn, so that a variant whose line
    coincides with an earlier one's, e.g. two contact laws that agree on a run, still shows as a
    thin line inside it) of each variant label."""
    from . import plots

    labels = list(labels)
    return {lab: {"color": plots.colour_of(lab), "lw": lw}
            for lab, lw in zip(labels, plots.widths(len(labels)))}


def _split(results: dict[str, object]) -> tuple[dict[str, Trajectory], dict[str, str]]:
    """Trajectories and failure messages of one run's variants."""
    trajs = {k: v for k, v in results.items() if isinstance(v, Trajectory)}
    failed = {k: str(v) for k, v in results.items() if isinstance(v, SimulationError)}
    return trajs, failed


def _measured(run: str, quantity: str) -> float | None:
    """The measured figure of ``quantity`` on ``run``, if the thesis gives one."""
    return next((r.measured for r in get(run).references if r.quantity == quantity), None)


def draw_paths(run: str, results: dict[str, object]) -> tuple[Figure, str]:
    """Every variant on ``run`` with the measured result drawn in: the curve as a top view of
    the marker traces with the measured circle, a straight or incline run as the distance from
    the start against time with the measured distance at the end.

    Parameters
    ----------
    run : str
        ``"straight"``, ``"curve"`` or ``"incline"``.
    results : dict
        ``{variant: Trajectory or SimulationError}`` for the run.

    Returns
    -------
    fig : matplotlib.figure.Figure
        The figure (not registered with pyplot).
    caption : str
        Plain-text caption saying what the figure shows.
    """
    from matplotlib.figure import Figure
    from matplotlib.patches import Circle, Polygon

    from . import plots

    trajs, failed = _split(results)
    styles = _styles(results)
    fig = Figure(figsize=(10, 6.5) if run == "curve" else (9, 4.5), layout="constrained")
    ax = fig.add_subplot()
    if run == "curve":
        diameter = _measured(run, "marker_circle_diameter")
        if trajs:
            plots.draw_outlines(next(iter(trajs.values())), ax)
        for lab, tr in trajs.items():
            st = styles[lab]
            mk = tr.point_path(MARKER)
            fit = tr.circle(MARKER)
            ax.plot(*tr.plane_xy.T, color=st["color"], lw=0.6, alpha=0.6, label="_cg")
            text = (f"⌀ {fit.diameter:.2f} m, rms {1000 * fit.residual:.2g} mm"
                    if fit.diameter is not None else "no circle")
            ax.plot(*mk.T, **st, label=f"{lab}: marker {text}", zorder=3)
            i0 = int(np.searchsorted(tr.t, fit.t_from))
            ax.plot(*mk[i0], marker="o", ms=5, color=st["color"], ls="none", label="_start",
                    zorder=4)
            if fit.diameter is not None:
                ax.add_patch(Circle(fit.centre, diameter / 2, fill=False, ec=st["color"],
                                    ls=":", lw=1.4, zorder=2))
        ax.plot([], [], color="k", ls=":", label=f"measured marker circle ⌀ {diameter:.2f} m")
        ax.plot([], [], color="k", marker="o", ms=5, ls="none", label="start of the steady part")
        ax.plot([], [], color="k", lw=0.6, label="CG path (thin)")
        ax.add_patch(Polygon(np.zeros((4, 2)), fill=False, ec=plots.OUTLINE_COLOUR,
                             label="robot outline (first variant)"))
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel("x, plane (m)")
        ax.set_ylabel("y, plane (m)")
        caption = (
            f"Curve run: the path of the pen marker {abs(MARKER[0]):.2f} m behind the CG (thick) "
            "and of the CG (thin) of each model variant, in the floor plane, with the first "
            f"variant's outline at {plots.OUTLINES_PER_RUN} instants (grey); the dot marks where "
            "its steady part starts, the part its circle is fitted to. The dotted circles are "
            f"the measured marker circle, ⌀ {diameter:.2f} m. Its position was not recorded, so "
            "each is centred on the least-squares circle through that variant's own steady "
            "marker path (in the variant's colour): a variant matches where its marker trace "
            "lies on its dotted circle. A variant whose steady part is no circle (too little "
            "turn, or too large a residual) gets none.")
    else:
        dist = _measured(run, "distance")
        for lab, tr in trajs.items():
            plots.distance_time(tr, ax, label=f"{lab}: {tr.distance():.2f} m", legend=False,
                                **styles[lab])
        if trajs:
            plots.mark_target(ax, max(tr.t[-1] for tr in trajs.values()), dist, "measured")
        where = "on the lab floor" if run == "straight" else "in the plane of the 10° ramp"
        caption = (
            f"{run.capitalize()} run: the CG distance from the start {where} against time, "
            "for each model variant (the question of a straight run is how far it gets; its "
            f"path is a straight line). The black diamond is the measured distance, {dist:.2f} "
            "m at the end of the run: a variant matches where its line ends on the diamond.")
    ax.grid(True, alpha=0.3)
    plots.legend_outside(ax)
    ax.set_title(get(run).description, fontsize=9)
    return fig, caption + _THINNER + _not_drawn(failed)


def path_figure(run: str, results: dict[str, object]) -> tuple[str, str]:
    """:func:`draw_paths` as ``(PNG data URI, caption)``."""
    fig, caption = draw_paths(run, results)
    return _png_data_uri(fig), caption


def draw_velocities(run: str, results: dict[str, object]) -> tuple[Figure, str]:
    """Body velocities vx, vy and yaw rate wz against time, every variant, one subplot each.

    Parameters
    ----------
    run : str
        The run's name (for the caption).
    results : dict
        ``{variant: Trajectory or SimulationError}`` for the run.

    Returns
    -------
    fig : matplotlib.figure.Figure
        The figure (not registered with pyplot).
    caption : str
        Plain-text caption saying what the figure shows.
    """
    from matplotlib.figure import Figure

    from . import plots

    trajs, failed = _split(results)
    styles = _styles(results)
    fig = Figure(figsize=(9, 7), layout="constrained")
    axes = fig.subplots(3, 1, sharex=True)
    names = ("vx, forward (m/s)", "vy, leftward (m/s)", "yaw rate wz (rad/s)")
    for k, (ax, name) in enumerate(zip(axes, names, strict=True)):
        for lab, tr in trajs.items():
            ax.plot(tr.t, tr.velocity[:, k], **styles[lab], label=lab)
        plots.floor_span(ax)
        ax.set_ylabel(name)
        ax.set_xlabel("t (s)")
        ax.tick_params(labelbottom=True)
        ax.grid(True, alpha=0.3)
    plots.legend_outside(axes[0])
    axes[0].set_title(get(run).description, fontsize=9)
    caption = (f"{run.capitalize()} run: body-axis velocities of the CG, forward vx and "
               "leftward vy (m/s), and the yaw rate wz (rad/s, positive turning left) against "
               "time, one panel each, for each model variant.")
    return fig, caption + _THINNER + _not_drawn(failed)


def velocity_figure(run: str, results: dict[str, object]) -> tuple[str, str]:
    """:func:`draw_velocities` as ``(PNG data URI, caption)``."""
    fig, caption = draw_velocities(run, results)
    return _png_data_uri(fig), caption


def validation_figure(rows: list[Row]) -> tuple[str, str]:
    """Measured against simulated, one panel per row (:func:`skidsteer.workflows.validate.figure`).

    Returns
    -------
    uri : str
        The figure as a PNG data URI.
    caption : str
        Plain-text caption saying what the figure shows.
    """
    import matplotlib.pyplot as plt

    fig = validate.figure(rows)
    uri = _png_data_uri(fig)
    plt.close(fig)
    caption = ("Each validation row as a panel: every model's result (dot, in the model's "
               "colour in every figure of this page), the thesis's MATLAB and ADAMS models "
               "beside them, and the target as a vertical line: solid black where it was "
               "measured on the robot, dashed grey where it is inferred from a measurement (no "
               "percent error against it), dotted where it is the listing's own published "
               "figure. Percentages are errors against the target; a model without a figure "
               "says why.")
    return uri, caption


def _not_drawn(failed: dict[str, str]) -> str:
    return "".join(f" Not drawn: {lab} ({validate.failure_word(msg)}: {msg})."
                   for lab, msg in failed.items())


# ---- HTML pieces -----------------------------------------------------------------------------

def _e(text: object) -> str:
    return html.escape(str(text), quote=True)


def _swatch(label: str) -> str:
    """A square in the model's figure colour (:func:`skidsteer.views.plots.colour_of`), before its
    name in a table head, so the table and the figures read alike."""
    from . import plots

    return (f'<span style="color:{plots.colour_of(label)}" aria-hidden="true">&#9632;</span> ')


def validation_table(rows: list[Row]) -> str:
    """The validation table as HTML: each target with its basis, the thesis's MATLAB and ADAMS
    figures, and every variant's result (circles with their fit residual).

    Parameters
    ----------
    rows : list of Row
        From :func:`skidsteer.workflows.validate.validation_rows`.

    Returns
    -------
    str
        A ``<table id="validation">`` with its notes.
    """
    models = list(rows[0].models) if rows else []
    head = ["thesis MATLAB", "thesis ADAMS", *models]
    out = ['<table id="validation">', "<thead><tr>", '<th class="text">run</th>',
           '<th class="text">quantity (m)</th>', "<th>target</th>", '<th class="text">basis</th>',
           *(f"<th>{_swatch(h)}{_e(h)}</th>" for h in head), "</tr></thead>", "<tbody>"]
    for r in rows:
        tds = [f"<td>{_e(validate.target_cell(r))}</td>",
               f'<td class="text" title="{_e(r.source)}">{_e(r.basis)}</td>',
               *(f"<td>{_e(c)}</td>" for c in (cell(r.matlab, r.thesis_error("matlab")),
                                               cell(r.adams, r.thesis_error("adams"))))]
        for m in models:
            text = validate.model_cell(r, m)
            why = r.failures.get(m) or r.no_circle.get(m)
            if why:
                tds.append(f'<td class="failed" title="{_e(why)}">{_e(text)}</td>')
            else:
                tds.append(f"<td>{_e(text)}</td>")
        out.append(f'<tr><td class="text">{_e(r.run)}</td>'
                   f'<td class="text" title="{_e(QUANTITIES[r.quantity][0])}">'
                   f"{_e(r.quantity)}</td>{''.join(tds)}</tr>")
    out.append("</tbody></table>")
    out.append(f'<p class="note">{_e(validate.BASIS_NOTE)} '
               "Quantities: " + "; ".join(f"{_e(q)}: {_e(d)}" for q, (d, _) in QUANTITIES.items()
                                          if any(r.quantity == q for r in rows)) + ".</p>")
    items = validate.row_notes(rows)
    if items:
        out.append('<ul class="note">' + "".join(f"<li>{_e(i)}</li>" for i in items) + "</ul>")
    return "\n".join(out)


def prediction_table(predictions: list[Prediction]) -> str:
    """The predictive results as HTML: calibration set, fitted values, fit and held-out errors.

    Parameters
    ----------
    predictions : list of Prediction
        From :func:`skidsteer.workflows.validate.predictive`.

    Returns
    -------
    str
        A ``<table id="predictions">``.
    """
    out = ['<table id="predictions">', "<thead><tr>",
           *(f'<th class="text">{h}</th>' for h in validate.PREDICTION_COLUMNS),
           "</tr></thead>", "<tbody>"]
    for p in predictions:
        cells = validate.prediction_cells(p)
        out.append("<tr>" + "".join(f'<td class="text">{_e(c)}</td>' for c in cells) + "</tr>")
    out.append("</tbody></table>")
    out.append('<p class="note">Each row calibrates the slip model with one contact law on the '
               "runs named, starting from the unmeasured constants' default values, and predicts "
               "the held-out runs; errors in percent against the measured figures. "
               "“(bound)”: the fit ended at the parameter's bound.</p>")
    return "\n".join(out)


def _fitted_table(predictions: list[Prediction]) -> str:
    """Every prediction's fitted parameter values, full precision, with units."""
    out = ['<table id="fitted">', "<thead><tr>",
           *(f'<th class="text">{h}</th>' for h in ("law", "calibrated on", "parameter",
                                                     "vehicle-file key")),
           "<th>value</th>", '<th class="text">unit</th>', "</tr></thead>", "<tbody>"]
    for p in predictions:
        for k, v in p.fitted.items():
            par = PARAMETERS.get(k)
            path, unit = (par.path, par.unit) if par else ("", "")
            bound = " (at bound)" if k in p.at_bound else ""
            out.append(f'<tr><td class="text">{_e(p.law)}</td>'
                       f'<td class="text">{_e(" + ".join(p.calibrated_on))}</td>'
                       f'<td class="text">{_e(k)}</td><td class="text">{_e(path)}</td>'
                       f"<td>{v:.6g}{_e(bound)}</td><td class=\"text\">{_e(unit)}</td></tr>")
    out.append("</tbody></table>")
    return "\n".join(out)


def terrain_figure(name: str, traj: Trajectory) -> tuple[str, str]:
    """The run on its ground: top view (hillshade, friction patches, CG path) and the side
    profile of z, roll and pitch (:func:`skidsteer.views.plots.terrain_top_view`,
    :func:`~skidsteer.views.plots.terrain_profile`)."""
    import matplotlib.pyplot as plt

    from . import plots

    fig = plt.figure(figsize=(12, 5), layout="constrained")
    grid = fig.add_gridspec(2, 2)
    plots.terrain_top_view(traj, fig.add_subplot(grid[:, 0]))
    z_ax = fig.add_subplot(grid[0, 1])
    plots.terrain_profile(traj, (z_ax, fig.add_subplot(grid[1, 1], sharex=z_ax)))
    uri = _png_data_uri(fig)
    plt.close(fig)
    return uri, (f"{name}: the ground ({traj.terrain.describe()}) seen from above with the "
                 f"CG path of model {plots.label_of(traj)}, and the run's height, roll and "
                 "pitch along its path.")


def terrain_table(runs: dict[str, Trajectory]) -> str:
    """One row per run on ground other than one plane: its ground, the height range of the
    ground under the CG (m), the largest |roll| and |pitch| (degrees) and the friction
    classes, if any."""
    from . import plots

    head = ("<tr><th class='text'>run</th><th class='text'>model</th><th class='text'>ground"
            "</th><th>ground under the CG, min – max (m)</th><th>max |roll| (°)</th>"
            "<th>max |pitch| (°)</th><th class='text'>friction classes (µ)</th></tr>")
    rows = [head]
    for name, tr in runs.items():
        z = tr.terrain.height(tr.pose[:, 0], tr.pose[:, 1])
        fm = tr.terrain.friction_map
        classes = ("—" if fm is None else ", ".join(f"{n} {m:g}" for n, m in fm.classes)
                   or "µ grid")
        rows.append(
            f"<tr><td class='text'>{_e(name)}</td><td class='text'>"
            f"{_swatch(plots.label_of(tr))}{_e(plots.label_of(tr))}</td><td class='text'>"
            f"{_e(tr.terrain.describe())}</td><td>{z.min():.3f} – {z.max():.3f}</td>"
            f"<td>{np.degrees(np.abs(tr.pose[:, 3]).max()):.1f}</td>"
            f"<td>{np.degrees(np.abs(tr.pose[:, 4]).max()):.1f}</td>"
            f"<td class='text'>{_e(classes)}</td></tr>")
    return '<table id="terrain-table">' + "".join(rows) + "</table>"


def _figure(fig_id: str, uri: str, caption: str) -> str:
    return (f'<figure id="{_e(fig_id)}"><img src="{uri}" alt="{_e(caption)}">'
            f"<figcaption>{_e(caption)}</figcaption></figure>")


def build_html(vehicle: Vehicle, rows: list[Row], trajectories: dict,
               predictions: list[Prediction] | None = None,
               terrain_runs: dict[str, Trajectory] | None = None) -> str:
    """The report as one self-contained HTML page.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle the rows were simulated with (its TOML is printed; each slip variant uses
        it with ``contact.law`` set to the variant's law).
    rows : list of Row
        From :func:`skidsteer.workflows.validate.validation_rows`.
    trajectories : dict
        ``{run: {variant: Trajectory or SimulationError}}`` as filled by
        :func:`~skidsteer.workflows.validate.validation_rows`; each of :data:`MEASURED_RUNS` present gets
        a path figure and a velocity figure.
    predictions : list of Prediction, optional
        From :func:`skidsteer.workflows.validate.predictive`; adds the predictive and fitted-value tables.
    terrain_runs : dict, optional
        ``{name: Trajectory}`` of runs on ground other than one plane; adds the terrain section
        (:func:`terrain_table`, one :func:`terrain_figure` each).

    Returns
    -------
    str
        The HTML text: inline CSS, PNG figures as data URIs, no scripts, no external resources.
    """
    parts = ["<!DOCTYPE html>", '<html lang="en">', "<head>", '<meta charset="utf-8">',
             '<meta name="viewport" content="width=device-width, initial-scale=1">',
             f"<title>skidsteer validation report — {_e(vehicle.name)}</title>",
             f"<style>{_CSS}</style>", "</head>", "<body>",
             "<h1>skidsteer validation report</h1>",
             (f"<p>Vehicle <b>{_e(vehicle.name)}</b>; skidsteer {_e(__version__)}. Each of "
              "our model variants against what the thesis measured on the robot; the thesis's "
              "MATLAB and ADAMS figures are shown beside them as other models, and inferred "
              "figures without errors (docs/validation.md).</p>"),
             '<h2 id="validation-heading">Validation</h2>', validation_table(rows)]
    if rows:
        parts.append(_figure("fig-validation", *validation_figure(rows)))
    if predictions is not None:
        parts += ['<h2 id="predictions-heading">Predictive mode</h2>',
                  prediction_table(predictions)]
    parts.append('<h2 id="figures-heading">Figures</h2>')
    for run in MEASURED_RUNS:
        if run not in trajectories:
            continue
        parts.append(f"<h3>{_e(run)}</h3>")
        parts.append(_figure(f"fig-{run}-paths", *path_figure(run, trajectories[run])))
        parts.append(_figure(f"fig-{run}-velocities",
                             *velocity_figure(run, trajectories[run])))
    if terrain_runs:
        parts += ['<h2 id="terrain-heading">Terrain</h2>',
                  ("<p>Runs on ground other than one plane (docs/terrain.md): the ground, how "
                   "high it takes the robot and how far it rolls and pitches it.</p>"),
                  terrain_table(terrain_runs)]
        for k, (name, tr) in enumerate(terrain_runs.items()):
            parts.append(_figure(f"fig-terrain-{k}", *terrain_figure(name, tr)))
    parts += ['<h2 id="parameters-heading">Parameters</h2>',
              ("<p>Vehicle file used by every variant (the slip variants set "
               "<code>contact.law</code> to their own law):</p>"),
              f'<pre id="vehicle-toml">{_e(dumps(vehicle))}</pre>']
    if predictions is not None:
        start = ", ".join(f"{k} = {v:g}" for k, v in validate.UNCALIBRATED.items())
        parts += [(f"<p>Fitted values of each prediction. Every other value is the vehicle "
                   f"file's, except the unmeasured constants, which each calibration starts "
                   f"from (and keeps where it does not fit them): {_e(start)}, and "
                   f"contact.lateral_friction_coefficient = the measured µ.</p>"),
                  _fitted_table(predictions)]
    parts += ["</body>", "</html>", ""]
    return "\n".join(parts)


# ---- running it ------------------------------------------------------------------------------

def terrain_model() -> str:
    """The model the report runs terrain scenarios with: the 3-D body model where it is
    installed (``body3d``), else MuJoCo."""
    from ..simulate import MODELS

    return "body3d" if "body3d" in MODELS else "mujoco"


def run_terrain(vehicle: Vehicle, scenario: str) -> Trajectory:
    """One terrain scenario (a built-in name or a TOML file) with :func:`terrain_model`."""
    from ..scenarios import resolve
    from ..simulate import simulate

    sc = resolve(scenario)
    if terrain_model() == "mujoco":
        from ..backends.mujoco import simulate_mujoco
        return simulate_mujoco(vehicle, sc)
    return simulate(vehicle, sc, model=terrain_model())


def write_report(path: str | os.PathLike, vehicle: Vehicle | None = None, predict: bool = True,
                 progress: Callable[[str], None] | None = None,
                 terrain_scenarios: tuple[str, ...] = ()) -> None:
    """Run the validation (and the predictive mode) and write the HTML report atomically.

    Parameters
    ----------
    path : str or path-like
        HTML file to write; its directory must exist.
    vehicle : Vehicle, optional
        Default: the Pioneer 3-AT preset.
    predict : bool
        Also calibrate on each subset of the measured runs and predict the rest (a few minutes).
    progress : callable, optional
        ``progress(done, total, what)`` before each slow step (the validation runs, the
        predictive calibrations, the figures), e.g. :class:`skidsteer.progress.Steps`.
    terrain_scenarios : scenario names or TOML files run on their own ground
        (:func:`run_terrain`) for the terrain section.

    Raises
    ------
    ParameterError
        If the output directory does not exist (checked before any simulation).
    """
    check_output(path, "report path")
    vehicle = vehicle or pioneer3at()
    from ..scenarios import resolve
    for sc in terrain_scenarios:  # a bad name fails before any simulation
        resolve(sc)
    trajectories: dict = {}
    rows = validate.validation_rows(vehicle, trajectories=trajectories, progress=progress)
    predictions = validate.predictive(vehicle, progress=progress) if predict else None
    terrain_runs = {}
    for k, sc in enumerate(terrain_scenarios):
        if progress:
            progress(k, len(terrain_scenarios), f"terrain run {sc}")
        terrain_runs[sc] = run_terrain(vehicle, sc)
    if progress:
        progress(0, 1, "drawing the figures")
    atomic_write_text(path, build_html(vehicle, rows, trajectories, predictions,
                                       terrain_runs))
    if progress:
        progress(1, 1, "figures drawn")


def run_cli(args: argparse.Namespace) -> int:
    """Run the ``report`` sub-command; returns the exit code 0 (errors raise ParameterError)."""
    vehicle = load_or_preset(args.vehicle)
    from ..progress import Steps

    with Steps("report") as steps:
        write_report(args.output, vehicle, predict=args.predict, progress=steps,
                     terrain_scenarios=tuple(args.terrain_run or ()))
    print(f"wrote {args.output}")
    return 0


