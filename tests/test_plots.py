"""Figures: each answers its run's question, every axis is labelled with its unit, no panel is
empty, legends sit outside the data, and each model has one colour in every figure."""

import re

import matplotlib
import numpy as np
import pytest
from matplotlib.colors import to_hex, to_rgb
from matplotlib.legend import Legend
from matplotlib.patches import Circle, Polygon

import skidsteer as ss
from skidsteer.logs import cli as logs_cli
from skidsteer.logs.fit import Prediction
from skidsteer.views import plots, report
from skidsteer.workflows import sweep, validate
from skidsteer.workflows.compare import ComparisonResult

matplotlib.use("Agg")

UNIT = re.compile(r"\([^()]+\)")  # "(m)", "(rad/s)", "(N)": a unit in parentheses

# A 2 s curve with two slip laws and a 1 s straight run with coulomb and slip, on scipy: under
# a second each (coulomb's curve takes seconds, so it drives straight here), long enough to turn
# well past plots.TURN_RAD (the curve turns 1.2-1.6 rad in 2 s) and to move 0.5 m.


def _slip(v, law, run, d):
    return ss.simulate(v.with_changes(**{"contact.law": law}), run, model="slip", duration=d)


@pytest.fixture(scope="module")
def runs():
    v = ss.pioneer3at()
    return {"curve": {"slip:anisotropic": _slip(v, "anisotropic", "curve", 2.0),
                      "slip:friction-circle": _slip(v, "friction-circle", "curve", 2.0)},
            "straight": {"coulomb": ss.simulate(v, "straight", duration=1.0),
                         "slip:friction-circle": _slip(v, "friction-circle", "straight", 1.0)}}


@pytest.fixture(scope="module")
def rows():
    """Hand-written rows (no simulation): a measured target, an inferred one with a figure the
    measurement implies, a variant that stalled, one with no circle and one far off the scale
    (the listing's 0 m on the lab floor)."""
    return [
        validate.Row(run="straight", quantity="distance", basis="measured", target=4.62,
                     matlab=4.79, adams=4.65,
                     models={"coulomb": 4.26, "thesis-listing": 0.0, "mujoco": None},
                     failures={"mujoco": "solver stalled: test"}),
        validate.Row(run="curve", quantity="cg_circle_diameter", basis="inferred", target=0.32,
                     matlab=0.25, adams=None,
                     models={"coulomb": 0.57, "thesis-listing": 0.3, "mujoco": None},
                     no_circle={"mujoco": "turns too little"},
                     implied={validate.ABEAM: 0.63}),
        validate.Row(run="listing-incline", quantity="distance", basis="published-model",
                     target=2.5, matlab=2.5, adams=None,
                     models={"coulomb": 2.84, "thesis-listing": 2.517, "mujoco": 2.82}),
    ]


@pytest.fixture(scope="module")
def figures(runs, rows):
    """Every figure the package draws, by name."""
    figs = {}
    for run, trajs in runs.items():
        figs[f"summary-{run}"] = plots.summary(next(iter(trajs.values())))
        target = (4.62, "measured") if run == "straight" else None
        figs[f"compare_paths-{run}"] = plots.compare_paths(trajs, title=run, target=target)
        a, m = trajs.values()
        # the MuJoCo comparison's figure, with the slip run standing in for MuJoCo's: the
        # figure code needs only the two trajectories
        figs[f"compare-{run}"] = ComparisonResult(
            scenario=run, analytic=a, mujoco=m, end_position_error=0.0, heading_error=0.0,
            path_deviation=np.hypot(*(a.plane_xy - m.plane_xy).T), load_error=np.zeros(4)).plot()
        figs[f"report-{run}-paths"] = report.draw_paths(run, trajs)[0]
        figs[f"report-{run}-velocities"] = report.draw_velocities(run, trajs)[0]
    figs["validation"] = validate.figure(rows)
    rng = np.random.default_rng(1)
    figs["sweep"] = sweep.scatter({"end_x": rng.normal(4, 0.1, 50),
                                   "end_y": rng.normal(0, 0.1, 50)}, model="coulomb")
    # drive-log predictions, synthetic: one log with currents and one without (whose current
    # panels must then be left out, not drawn empty)
    t = np.linspace(0, 5, 51)
    logs = [Prediction(name=n, terrain="ICE", t=t, dt=0.1, wz=0.2 + 0.01 * rng.normal(size=51),
                       best_kinematic=None if c is None else "chi_lag", vx=0.5 + 0 * t,
                       predictions={"model": 0.2 + 0 * t, "differential_drive": 0.3 + 0 * t,
                                    **({} if c is None else {"best_kinematic": c})},
                       current=cur, model_current=None if cur is None else cur + 0.1,
                       turning_fraction=1.0)
            for n, c, cur in (("ICE/a", 0.21 + 0 * t, np.full((51, 2), 3.0)),
                              ("ICE/b", None, None))]
    figs["logs"] = logs_cli.plot_predictions(logs)
    for fig in figs.values():
        fig.draw_without_rendering()  # layout and legend positions are fixed at draw time
    yield figs
    import matplotlib.pyplot as plt

    for fig in figs.values():
        plt.close(fig)


def _has_data(ax) -> bool:
    return (any(len(line.get_xdata()) for line in ax.get_lines())
            or any(len(c.get_offsets()) for c in ax.collections)
            or any(isinstance(p, (Polygon, Circle)) for p in ax.patches))


def _numeric_ticks(axis) -> bool:
    labels = [t.get_text() for t in axis.get_ticklabels() if t.get_text()]
    return not labels or all(re.fullmatch(r"[−\-+0-9.e ]+", t) for t in labels)


def test_every_axes_has_labelled_axes_with_units(figures):
    for name, fig in figures.items():
        for ax in fig.axes:
            for axis, text in (("x", ax.get_xlabel()), ("y", ax.get_ylabel())):
                assert text.strip(), f"{name}: {axis} axis without a label"
                if _numeric_ticks(ax.xaxis if axis == "x" else ax.yaxis):
                    assert UNIT.search(text), f"{name}: {axis} label {text!r} has no unit"


def test_no_empty_axes_and_no_3d_panel_on_flat_ground(figures):
    for name, fig in figures.items():
        assert fig.axes, name
        for ax in fig.axes:
            assert _has_data(ax), f"{name}: empty panel {ax.get_title()!r}"
            assert ax.name != "3d", name


def _display_points(ax) -> np.ndarray:
    """Display coordinates of every drawn data point of ``ax`` (inside its clip box)."""
    pts = [ax.transData.transform(np.column_stack(
        [np.asarray(line.get_xdata(), float), np.asarray(line.get_ydata(), float)]))
        for line in ax.get_lines() if len(line.get_xdata())]
    pts += [ax.transData.transform(c.get_offsets()) for c in ax.collections
            if len(c.get_offsets())]
    pts += [p.get_transform().transform(p.get_path().vertices) for p in ax.patches
            if isinstance(p, (Polygon, Circle)) and np.ptp(p.get_path().vertices) > 0]
    if not pts:
        return np.zeros((0, 2))
    p = np.vstack(pts)
    box = ax.get_window_extent()
    inside = ((p[:, 0] >= box.x0) & (p[:, 0] <= box.x1)
              & (p[:, 1] >= box.y0) & (p[:, 1] <= box.y1))
    return p[inside & np.isfinite(p).all(axis=1)]


def _legends(fig) -> list[Legend]:
    return [*fig.legends, *(ax.get_legend() for ax in fig.axes if ax.get_legend())]


def test_legends_cover_no_data_and_no_panel(figures):
    n_legends = 0
    for name, fig in figures.items():
        for leg in _legends(fig):
            n_legends += 1
            box = leg.get_window_extent()
            for ax in fig.axes:
                p = _display_points(ax)
                covered = ((p[:, 0] > box.x0) & (p[:, 0] < box.x1)
                           & (p[:, 1] > box.y0) & (p[:, 1] < box.y1))
                assert not covered.any(), f"{name}: legend covers {covered.sum()} data points"
                # stricter: outside every panel, so it hides nothing there either
                assert not box.overlaps(ax.get_window_extent()), (
                    f"{name}: legend overlaps the panel {ax.get_title()!r}")
    assert n_legends >= len(figures)  # every figure has a legend (or the check tests nothing)


def _model_colours(fig) -> dict[str, set[str]]:
    """``{model label: colours}`` of the lines whose label names a model variant."""
    out: dict[str, set[str]] = {}
    for ax in fig.axes:
        for line in ax.get_lines():
            head = line.get_label().split(": ")[0]
            if head in plots.MODEL_COLOURS:
                out.setdefault(head, set()).add(to_hex(line.get_color()))
    return out


def test_one_colour_per_model_in_every_figure(figures):
    assert len(set(plots.MODEL_COLOURS.values())) == len(plots.MODEL_COLOURS)
    seen: dict[str, set[str]] = {}
    for fig in figures.values():
        for model, colours in _model_colours(fig).items():
            seen.setdefault(model, set()).update(colours)
    # every model the figures draw, in its palette colour and no other
    assert {"coulomb", "slip:friction-circle", "mujoco", "thesis MATLAB"} <= set(seen)
    for model, colours in seen.items():
        assert colours == {to_hex(plots.MODEL_COLOURS[model])}, model


def test_report_table_heads_carry_the_model_colours(rows):
    html = report.validation_table(rows)
    for model in ("coulomb", "mujoco", "thesis MATLAB"):
        assert f'color:{plots.colour_of(model)}"' in html


def test_straight_runs_are_distance_against_time_and_turning_runs_top_views(figures, runs):
    straight, curve = figures["summary-straight"].axes[0], figures["summary-curve"].axes[0]
    assert straight.get_xlabel() == "t (s)" and "distance" in straight.get_ylabel()
    # the distance line ends at the run's displacement (the validation quantity)
    line = next(ln for ln in straight.get_lines() if ln.get_label() == "coulomb")
    assert line.get_xdata()[-1] == runs["straight"]["coulomb"].t[-1]
    assert line.get_ydata()[-1] == pytest.approx(runs["straight"]["coulomb"].distance())
    assert "plane" in curve.get_xlabel() and curve.get_aspect() == 1.0
    # no circle fitted to (or drawn on) any run that does not turn
    for name, fig in figures.items():
        if "straight" in name:
            assert not any(isinstance(p, Circle) for ax in fig.axes for p in ax.patches), name
    assert figures["compare_paths-straight"].axes[0].get_xlabel() == "t (s)"
    # the measured distance is marked on the straight run's figures
    for name in ("compare_paths-straight", "report-straight-paths"):
        ax = figures[name].axes[0]
        assert any("measured distance 4.62 m" in ln.get_label() for ln in ax.get_lines())


def test_top_view_draws_about_ten_grey_outlines_with_grey_wheels(runs):
    ax = plots.top_view(runs["curve"]["slip:anisotropic"])
    bodies = [p for p in ax.patches if isinstance(p, Polygon) and not p.get_fill()
              and np.ptp(p.get_xy()) > 0]
    wheels = [p for p in ax.patches if isinstance(p, Polygon) and p.get_fill()]
    assert len(bodies) == plots.OUTLINES_PER_RUN
    assert len(wheels) == 4 * plots.OUTLINES_PER_RUN
    drawn = [p.get_edgecolor() for p in bodies + wheels] + [p.get_facecolor() for p in wheels]
    for rgb in map(to_rgb, drawn):
        assert rgb[0] == rgb[1] == rgb[2], "outlines and wheels are grey, no model colour"
    matplotlib.pyplot.close(ax.figure)


def test_velocity_panels_keep_units_apart(figures):
    fig = figures["summary-curve"]
    ylabels = [ax.get_ylabel() for ax in fig.axes]
    assert "body velocity (m/s)" in ylabels and "yaw rate wz (rad/s)" in ylabels
    for label in ylabels:  # no panel mixes m/s and rad/s
        assert not ("m/s" in label and "rad/s" in label)


def test_validation_figure_marks_each_target_by_basis(figures, rows):
    fig = figures["validation"]
    assert len(fig.axes) == len(rows)  # one panel a row, none left empty
    styles = {}
    for ax, r in zip(fig.axes, rows):
        verticals = [ln for ln in ax.get_lines()
                     if len(set(np.atleast_1d(ln.get_xdata()))) == 1
                     and ln.get_marker() in ("None", "", None)]
        target = [ln for ln in verticals if ln.get_xdata()[0] == r.target]
        assert target, r.run
        styles[r.basis] = (target[0].get_linestyle(), to_hex(target[0].get_color()))
        dots = {ln.get_label(): ln.get_xdata()[0] for ln in ax.get_lines()
                if ln.get_marker() == "o"}
        texts = " ".join(t.get_text() for t in ax.texts)
        for m, v in r.models.items():
            if v is None:
                continue
            refs = [r.target, *r.implied.values()]
            if any(abs(v - x) <= validate.OFF_SCALE * x for x in refs):
                assert dots[m] == v
            else:  # an arrowhead inside the panel's edge, its value written out
                arrow = next(ln for ln in ax.get_lines() if ln.get_label() == m)
                lo, hi = ax.get_xlim()
                assert arrow.get_marker() in "<>" and lo < arrow.get_xdata()[0] < hi
                assert f"{v:.3f} m" in texts
        for m in r.failures:
            assert "stalled" in texts
        for m in r.no_circle:
            assert "no circle" in texts
    assert len(set(styles.values())) == 3  # measured, inferred, published-model told apart


def test_summary_figure_is_written_atomically(tmp_path, runs):
    out = tmp_path / "s.png"
    runs["curve"]["slip:anisotropic"].plot(out)
    assert out.read_bytes()[:4] == b"\x89PNG"
    assert [p.name for p in tmp_path.iterdir()] == ["s.png"]


def test_wheel_load_plot_has_the_four_wheels_by_line_style(runs):
    ax = plots.wheel_loads(runs["straight"]["coulomb"])
    lines = ax.get_lines()
    assert [ln.get_label() for ln in lines] == ["N1 FL", "N2 FR", "N3 RL", "N4 RR"]
    assert len({ln.get_linestyle() for ln in lines}) == 4
    assert {to_hex(ln.get_color()) for ln in lines} == {plots.colour_of("coulomb")}
    matplotlib.pyplot.close(ax.figure)
