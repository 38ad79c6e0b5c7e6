"""Matplotlib figures of trajectories, each drawn for the question it answers. Never imported by
the core.

* :func:`top_view` — where a turning run goes: CG path and marker trace in the terrain plane,
  with grey robot outlines (about ten per run);
* :func:`distance_time` — how far a straight or incline run gets: CG distance from the start
  against time (a top view of a straight run is metres of empty space);
* :func:`path_panel` — whichever of the two answers the run's question (:func:`turns`);
* :func:`body_speeds`, :func:`yaw_rate` — body velocities (m/s) and yaw rate (rad/s), each in
  its own panel;
* :func:`wheel_loads` — normal loads of the four wheels (N), one line style per wheel;
* :func:`summary` — one run in four panels (six on ground other than one plane: the terrain's
  top view and the run's height, roll and pitch); :func:`compare_paths` — several runs
  overlaid;
* :func:`terrain_top_view` — a hillshade of the ground (friction patches outlined) under the
  CG path; :func:`terrain_profile` — z of the CG, the ground under it and each wheel's contact
  (if the model reports ``contact_z1..4``), roll and pitch, against the distance travelled.

Colours: one fixed colour per model variant in every figure (:data:`MODEL_COLOURS`,
:func:`colour_of`); measured figures are black, robot outlines grey, and wheels are told apart
by line style, never by a model colour. Legends sit outside the data (:func:`legend_outside`).
Figures are saved atomically (temporary file, then rename).
"""

from __future__ import annotations

import os
import zlib
from pathlib import Path

import matplotlib

if os.environ.get("MPLBACKEND") is None:
    matplotlib.use("Agg")

from typing import Protocol

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.patches import Polygon

from ..metrics import MARKER
from ..vehicle import atomic_output, pioneer3at


class Run(Protocol):
    """What the figures read of a run; :class:`skidsteer.trajectory.Trajectory` is one. A
    protocol, not the class, so that this module (layer 1) imports nothing above it: the
    trajectory draws itself through this module, never the other way round."""

    t: np.ndarray
    velocity: np.ndarray
    plane_xy: np.ndarray
    heading: np.ndarray
    outputs: dict
    vehicle: object
    terrain: object
    model: str
    scenario: str | None

    def point_path(self, point: tuple[float, float]) -> np.ndarray: ...

    def distance(self) -> float: ...

MODEL_COLOURS: dict[str, str] = {
    "coulomb": "#1f77b4",                   # blue
    "thesis-listing": "#9467bd",            # purple
    "slip:friction-circle": "#2ca02c",      # green
    "slip:anisotropic": "#ff7f0e",          # orange
    "slip:shear-displacement": "#8c564b",   # brown
    "mujoco": "#d62728",                    # red
    "thesis MATLAB": "#17becf",             # cyan
    "thesis ADAMS": "#bcbd22",              # olive
}
"""The one colour of each model variant (labels as :data:`skidsteer.workflows.validate.VARIANTS`, plus
the thesis's own MATLAB and ADAMS models), in every figure and in the HTML report."""

_SPARE_COLOURS = ("#e377c2", "#393b79", "#637939", "#8c6d31", "#843c39")
"""Colours of labels outside :data:`MODEL_COLOURS`, chosen by a hash of the label (so the same
label gets the same colour in every figure and every process)."""

MEASURED_COLOUR = "black"
"""Measured figures: black (inferred ones dashed, see :func:`target_style`)."""

OUTLINE_COLOUR = "0.68"
"""Robot body outlines (grey)."""

WHEEL_COLOUR = "0.86"
"""Wheel patches in the outlines (light grey, under the paths): wheels are no model."""

MIN_SPAN = 0.05
"""Velocity panels span at least ±0.05 m/s (rad/s), so that round-off of 1e-10 reads as zero,
not as a signal blown up to the panel's height."""

WHEEL_NAMES = ("FL", "FR", "RL", "RR")
WHEEL_STYLES = ("-", "--", "-.", ":")
"""Line style of each wheel's load (N1..N4 = FL, FR, RL, RR); the colour is the model's."""

OUTLINES_PER_RUN = 10
"""Robot outlines drawn along a run: evenly in time, first and last included."""

TURN_RAD = np.pi / 4
"""A run *turns* when its heading sweeps more than this (45°): its question is where it goes
(a top view); a run that turns less is asked how far it gets (distance against time)."""


def label_of(traj: Run) -> str:
    """The model-variant label of a run: ``"slip:<contact law>"`` for the slip model, the
    model's name otherwise (``"coulomb"``, ``"thesis-listing"``, ``"mujoco"``)."""
    if traj.model == "slip":
        return f"slip:{traj.vehicle.contact.law}"
    return traj.model


def colour_of(label: str) -> str:
    """The fixed colour of a model-variant label (:data:`MODEL_COLOURS`); ``"slip"`` alone is
    the slip model with the preset's law, and any other label gets a spare colour by hash."""
    if label in MODEL_COLOURS:
        return MODEL_COLOURS[label]
    if label == "slip":
        return MODEL_COLOURS.get(f"slip:{pioneer3at().contact.law}", _SPARE_COLOURS[0])
    return _SPARE_COLOURS[zlib.crc32(label.encode()) % len(_SPARE_COLOURS)]


def target_style(basis: str) -> dict:
    """Line style of a target figure by its basis: measured solid black, inferred dashed grey,
    a published model's figure dotted black."""
    return {"measured": {"color": MEASURED_COLOUR, "ls": "-", "lw": 1.6},
            "inferred": {"color": "0.45", "ls": "--", "lw": 1.4},
            }.get(basis, {"color": MEASURED_COLOUR, "ls": ":", "lw": 1.6})


def save_figure(fig, path: str | os.PathLike, dpi: int = 130) -> None:
    """Save ``fig`` to ``path`` atomically; the format follows the extension."""
    with atomic_output(path, suffix=Path(path).suffix or ".png") as tmp:
        fig.savefig(tmp, dpi=dpi, bbox_inches="tight")


def unique_handles(handles, labels) -> tuple[list, list[str]]:
    """Legend handles and labels without repeated labels (nor matplotlib's hidden ``_`` ones),
    first occurrence kept."""
    seen: dict[str, object] = {}
    for h, lab in zip(handles, labels):
        if not lab.startswith("_"):
            seen.setdefault(lab, h)
    return list(seen.values()), list(seen)


def legend_outside(ax, **kw):
    """A legend to the right of ``ax``, outside its data area, without repeated labels."""
    handles, labels = unique_handles(*ax.get_legend_handles_labels())
    if not labels:
        return None
    opts = {"loc": "upper left", "bbox_to_anchor": (1.02, 1.0), "borderaxespad": 0.0,
            "fontsize": 8, "frameon": False, **kw}
    return ax.legend(handles, labels, **opts)


def turns(traj: Run) -> bool:
    """Whether the run's heading sweeps more than :data:`TURN_RAD` (see there)."""
    h = np.unwrap(np.asarray(traj.heading, dtype=float))
    return bool(h.size and np.ptp(h) > TURN_RAD)


def _outline(cx, cy, yaw, length, width, dx=0.0, dy=0.0):
    """Corners of a length × width rectangle centred at body (dx, dy), placed at (cx, cy, yaw)."""
    hl, hw = length / 2, width / 2
    body = np.array([[hl, hw], [-hl, hw], [-hl, -hw], [hl, -hw]]) + [dx, dy]
    c, s = np.cos(yaw), np.sin(yaw)
    return body @ np.array([[c, s], [-s, c]]) + [cx, cy]


def draw_outlines(traj: Run, ax, n: int = OUTLINES_PER_RUN) -> None:
    """``n`` grey robot outlines (body, nose line, four dark-grey wheels) evenly in time."""
    if n <= 0:
        return
    g = traj.vehicle.geometry
    xy, yaw = traj.plane_xy, traj.heading
    for tk in np.linspace(traj.t[0], traj.t[-1], n):
        i = int(np.argmin(np.abs(traj.t - tk)))
        body = _outline(xy[i, 0], xy[i, 1], yaw[i], g.body_length, g.body_width,
                        dx=(g.cg_to_front_axle - g.cg_to_rear_axle) / 2)
        ax.add_patch(Polygon(body, closed=True, fill=False, ec=OUTLINE_COLOUR, lw=0.6,
                             zorder=1))
        for wx, wy in traj.vehicle.wheel_positions():
            wheel = _outline(xy[i, 0], xy[i, 1], yaw[i], 2 * g.wheel_radius, g.wheel_width,
                             dx=wx, dy=wy)
            ax.add_patch(Polygon(wheel, closed=True, fc=WHEEL_COLOUR, ec=OUTLINE_COLOUR,
                                 lw=0.3, zorder=0.5))
        nose = xy[i] + g.body_length / 2 * np.array([np.cos(yaw[i]), np.sin(yaw[i])])
        ax.plot([xy[i, 0], nose[0]], [xy[i, 1], nose[1]], color=OUTLINE_COLOUR, lw=0.6,
                zorder=1, label="_outline")


def style_key(ax, marker) -> None:
    """Legend entries for the line styles of a top view (the colours are the models')."""
    ax.plot([], [], color="k", lw=1.8, label="CG path")
    if marker is not None:
        ax.plot([], [], color="k", lw=1.0, ls="--",
                label=f"marker trace, {abs(marker[0]):.2f} m behind the CG")
    ax.add_patch(Polygon(np.zeros((4, 2)), closed=True, fill=False, ec=OUTLINE_COLOUR,
                         label="robot outline"))


def thesis_marker(traj: Run) -> tuple[float, float] | None:
    """The thesis's pen marker (:data:`skidsteer.metrics.MARKER`, 0.23 m behind the CG) where
    ``traj`` is of the robot that carried it, the Pioneer 3-AT; ``None`` for any other."""
    return MARKER if getattr(traj.vehicle, "name", None) == pioneer3at().name else None


def top_view(traj: Run, ax=None, marker="thesis", label: str | None = None,
             colour: str | None = None, outlines: int = OUTLINES_PER_RUN, legend: bool = True,
             lw: float = 1.8):
    """Top view in terrain-plane coordinates (m): CG path (solid), marker trace (dashed) in the
    model's colour, and ``outlines`` grey robot outlines evenly in time.

    For runs that turn (:func:`turns`); ``marker`` is a body point (x, y in m) or ``None``;
    the default ``"thesis"`` draws the thesis's marker on the Pioneer 3-AT only
    (:func:`thesis_marker`).
    """
    if isinstance(marker, str):
        marker = thesis_marker(traj)
    if ax is None:
        _, ax = plt.subplots(figsize=(7, 5), layout="constrained")
    name = label or label_of(traj)
    colour = colour or colour_of(name)
    draw_outlines(traj, ax, outlines)
    ax.plot(*traj.plane_xy.T, color=colour, lw=lw, label=name, zorder=3)
    if marker is not None:
        ax.plot(*traj.point_path(marker).T, color=colour, lw=1.0, ls="--", zorder=3,
                label="_marker")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x, plane (m)")
    ax.set_ylabel("y, plane (m)")
    ax.grid(True, alpha=0.3)
    if legend:
        style_key(ax, marker)
        legend_outside(ax)
    return ax


def distance_time(traj: Run, ax=None, label: str | None = None,
                  colour: str | None = None, legend: bool = True, **line):
    """CG distance from the start, ``|r(t) − r(0)|`` in the terrain plane (m), against time (s).

    The question of a straight or incline run: how far does it get, and how does it get there.
    """
    if ax is None:
        _, ax = plt.subplots(figsize=(7, 4), layout="constrained")
    name = label or label_of(traj)
    xy = traj.plane_xy
    d = np.hypot(*(xy - xy[0]).T)
    ax.plot(traj.t, d, **{"color": colour or colour_of(name), "lw": 1.8, "label": name, **line})
    ax.set_xlabel("t (s)")
    ax.set_ylabel("CG distance from start (m)")
    ax.grid(True, alpha=0.3)
    if legend:
        legend_outside(ax)
    return ax


def path_panel(traj: Run, ax=None, **kw):
    """:func:`top_view` for a run that turns, :func:`distance_time` for one that does not."""
    if turns(traj):
        return top_view(traj, ax, **kw)
    kw = {k: v for k, v in kw.items() if k in ("label", "colour", "legend", "lw")}
    return distance_time(traj, ax, **kw)


def floor_span(ax, span: float = MIN_SPAN) -> None:
    """Widen ``ax``'s y-limits to at least ±``span`` (:data:`MIN_SPAN`)."""
    lo, hi = ax.get_ylim()
    ax.set_ylim(min(lo, -span), max(hi, span))


def _speed_key(ax) -> None:
    ax.plot([], [], color="k", lw=1.5, label="vx, forward")
    ax.plot([], [], color="k", lw=1.5, ls="--", label="vy, leftward")


def body_speeds(traj: Run, ax=None, label: str | None = None, colour: str | None = None,
                legend: bool = True, **line):
    """Body-axis CG velocities against time (m/s): forward vx solid, leftward vy dashed."""
    if ax is None:
        _, ax = plt.subplots(figsize=(7, 3.5), layout="constrained")
    name = label or label_of(traj)
    c = colour or colour_of(name)
    style = {"lw": 1.5, **line}
    ax.plot(traj.t, traj.velocity[:, 0], color=c, label=name, **style)
    ax.plot(traj.t, traj.velocity[:, 1], color=c, label="_vy", **{**style, "ls": "--"})
    ax.set_xlabel("t (s)")
    ax.set_ylabel("body velocity (m/s)")
    ax.grid(True, alpha=0.3)
    floor_span(ax)
    if legend:
        _speed_key(ax)
        legend_outside(ax)
    return ax


def yaw_rate(traj: Run, ax=None, label: str | None = None, colour: str | None = None,
             legend: bool = True, **line):
    """Yaw rate wz against time (rad/s, positive turning left)."""
    if ax is None:
        _, ax = plt.subplots(figsize=(7, 3.5), layout="constrained")
    name = label or label_of(traj)
    ax.plot(traj.t, traj.velocity[:, 2], **{"color": colour or colour_of(name), "lw": 1.5,
                                            "label": name, **line})
    ax.set_xlabel("t (s)")
    ax.set_ylabel("yaw rate wz (rad/s)")
    ax.grid(True, alpha=0.3)
    floor_span(ax)
    if legend:
        legend_outside(ax)
    return ax


def mark_target(ax, t: float, value: float, basis: str = "measured", what: str = "distance"):
    """The target figure at time ``t`` on a distance–time panel: a filled black diamond for a
    measured figure, an open one for an inferred or published-model figure."""
    filled = basis == "measured"
    ax.plot([t], [value], ls="none", marker="D", ms=7, mew=1.5, zorder=4,
            color=MEASURED_COLOUR, mfc=MEASURED_COLOUR if filled else "white",
            label=f"{basis} {what} {value:.2f} m at {t:g} s")


def widths(n: int) -> list[float]:
    """Line widths of ``n`` overlaid runs, thinner in the order drawn, so a run whose line
    coincides with an earlier one's still shows as a thin line inside it."""
    return [max(3.0 - 0.5 * i, 0.8) for i in range(n)]


def load_names(traj: Run) -> list[str]:
    """The wheel-load outputs of the run's model: ``N1..N4`` (or the listing's ``Z1..Z4``)."""
    return [k for k in ("N1", "N2", "N3", "N4", "Z1", "Z2", "Z3", "Z4") if k in traj.outputs]


def wheel_loads(traj: Run, ax=None, label: str | None = None, colour: str | None = None,
                legend: bool = True, **line):
    """Normal loads N1..N4 (N) against time, in the model's colour, one line style per wheel
    (:data:`WHEEL_STYLES`; FL, FR, RL, RR)."""
    if ax is None:
        _, ax = plt.subplots(figsize=(7, 3.5), layout="constrained")
    name = label or label_of(traj)
    c = colour or colour_of(name)
    for k, ls, wheel in zip(load_names(traj), WHEEL_STYLES, WHEEL_NAMES):
        ax.plot(traj.t, np.abs(traj.outputs[k]), **{"color": c, "lw": 1.3, "ls": ls,
                                                    "label": f"{k} {wheel}", **line})
    ax.set_xlabel("t (s)")
    ax.set_ylabel("normal load (N)")
    ax.grid(True, alpha=0.3)
    if legend:
        legend_outside(ax)
    return ax


TERRAIN_GRID = 240
"""Nodes per side of the grid a terrain's top view is shaded on."""

CONTACT_HEIGHTS = ("contact_z1", "contact_z2", "contact_z3", "contact_z4")
"""Outputs a 3-D model may report: world z of each wheel's contact point, m (FL, FR, RL, RR)."""


def on_plane(traj: Run) -> bool:
    """Whether the run's ground is one plane with one µ (the four-panel figure's case)."""
    return bool(getattr(traj.terrain, "is_plane", True))


def terrain_extent(traj: Run, margin: float = 0.5) -> tuple[float, float, float, float]:
    """(x_min, x_max, y_min, y_max) of a top view, m: a heightmap's map, else the path's
    bounding box grown by ``margin`` (and by the robot's half length) on each side."""
    extent = getattr(traj.terrain, "extent", None)
    if extent is not None:
        return tuple(float(v) for v in extent)
    x, y = traj.pose[:, 0], traj.pose[:, 1]
    m = margin + traj.vehicle.geometry.body_length / 2
    return (float(x.min()) - m, float(x.max()) + m, float(y.min()) - m, float(y.max()) + m)


def terrain_top_view(traj: Run, ax=None, label: str | None = None,
                     colour: str | None = None, n: int = TERRAIN_GRID):
    """The ground under the run, seen from above: a hillshade (light from the north-west,
    matplotlib's ``LightSource``) of the heights on an ``n`` × ``n`` grid, the height as a
    colour bar, friction-map cells with another µ than their neighbours outlined (black
    contour lines at the µ boundaries), and the CG path (world X, Y) in the model's colour."""
    from matplotlib.colors import LightSource

    if ax is None:
        _, ax = plt.subplots(figsize=(7, 5.5), layout="constrained")
    x0, x1, y0, y1 = terrain_extent(traj)
    xs, ys = np.linspace(x0, x1, n), np.linspace(y0, y1, n)
    xx, yy = np.meshgrid(xs, ys)
    z = traj.terrain.height(xx, yy)
    ls = LightSource(azdeg=315, altdeg=45)
    span = float(np.ptp(z))
    shade = ls.shade(np.flipud(z), cmap=plt.get_cmap("terrain"), blend_mode="soft",
                     dx=xs[1] - xs[0], dy=ys[1] - ys[0], vert_exag=1.0,
                     vmin=float(z.min()), vmax=float(z.min()) + max(span, 1e-6))
    ax.imshow(shade, extent=(x0, x1, y0, y1), origin="upper", interpolation="bilinear",
              zorder=0)
    sm = plt.cm.ScalarMappable(cmap="terrain", norm=plt.Normalize(float(z.min()),
                                                                 float(z.min()) + max(span, 1e-6)))
    ax.figure.colorbar(sm, ax=ax, label="ground height z (m)", location="bottom", shrink=0.7)
    fm = traj.terrain.friction_map
    if fm is not None:
        mu = traj.terrain.friction(xx, yy, nominal=traj.vehicle.tyre.friction_coefficient)
        levels = np.unique(mu)
        if levels.size > 1:
            ax.contour(xx, yy, mu, levels=(levels[:-1] + levels[1:]) / 2, colors="k",
                       linewidths=1.0, zorder=2)
            ax.plot([], [], color="k", lw=1.0, label="friction patch edge")
    name = label or label_of(traj)
    ax.plot(traj.pose[:, 0], traj.pose[:, 1], color=colour or colour_of(name), lw=1.8,
            label=f"{name} CG path", zorder=3)
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal")
    ax.set_xlabel("world x (m)")
    ax.set_ylabel("world y (m)")
    ax.set_title(traj.terrain.describe(), fontsize=9)
    legend_outside(ax)
    return ax


def terrain_profile(traj: Run, axes=None, label: str | None = None,
                    colour: str | None = None):
    """Side profile against the distance travelled by the CG (m, along its path): on the
    first axes the CG's z, the ground under the CG and, if the model reports them
    (:data:`CONTACT_HEIGHTS`), each wheel's contact height; on the second roll and pitch
    (degrees, REP-103: pitch nose-down positive)."""
    if axes is None:
        _, axes = plt.subplots(2, 1, figsize=(7, 5), sharex=True, layout="constrained")
    name = label or label_of(traj)
    c = colour or colour_of(name)
    x, y, z = traj.pose[:, 0], traj.pose[:, 1], traj.pose[:, 2]
    s = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(x), np.diff(y)))])
    ax, bx = axes
    ax.plot(s, z, color=c, lw=1.8, label=f"{name} CG z")
    ax.plot(s, traj.terrain.height(x, y), color="0.35", lw=1.2, ls="-",
            label="ground under the CG")
    for k, ls, wheel in zip(CONTACT_HEIGHTS, WHEEL_STYLES, WHEEL_NAMES):
        if k in traj.outputs:
            ax.plot(s, traj.outputs[k], color=c, lw=0.9, ls=ls, label=f"{k} {wheel} contact")
    ax.set_ylabel("z (m)")
    ax.grid(True, alpha=0.3)
    legend_outside(ax)
    bx.plot(s, np.degrees(traj.pose[:, 3]), color=c, lw=1.5, ls="-", label="roll")
    bx.plot(s, np.degrees(traj.pose[:, 4]), color=c, lw=1.5, ls="--", label="pitch")
    bx.set_xlabel("distance along the CG path (m)")
    bx.set_ylabel("angle (°)")
    bx.grid(True, alpha=0.3)
    legend_outside(bx)
    return axes


def summary(traj: Run, path: str | os.PathLike | None = None):
    """One run in four panels: where it goes (top view) or how far it gets (distance against
    time), body velocities, yaw rate and wheel loads; on ground other than one plane, six:
    the terrain's top view with the path, body velocities, the side profile (z; roll and
    pitch) and the wheel loads."""
    if on_plane(traj):
        fig, axes = plt.subplots(2, 2, figsize=(12, 7.5), layout="constrained")
        path_panel(traj, axes[0, 0])
        body_speeds(traj, axes[0, 1])
        yaw_rate(traj, axes[1, 0], legend=False)
        wheel_loads(traj, axes[1, 1])
        ground = f"slope {traj.terrain.slope_deg:.1f}°"
    else:
        fig = plt.figure(figsize=(13, 10), layout="constrained")
        grid = fig.add_gridspec(3, 2)
        terrain_top_view(traj, fig.add_subplot(grid[0:2, 0]))
        body_speeds(traj, fig.add_subplot(grid[0, 1]))
        profile = fig.add_subplot(grid[1, 1])
        terrain_profile(traj, (profile, fig.add_subplot(grid[2, 1], sharex=profile)))
        wheel_loads(traj, fig.add_subplot(grid[2, 0]))
        ground = traj.terrain.describe()
    fig.suptitle(f"{traj.scenario or 'run'}: model {label_of(traj)}, {traj.t[-1]:.2f} s, "
                 f"{ground}, distance {traj.distance():.3f} m", fontsize=11)
    if path is not None:
        save_figure(fig, path)
        plt.close(fig)
    return fig


def compare_paths(trajs: dict[str, Run], path: str | os.PathLike | None = None,
                  title: str = "", target: tuple[float, str] | None = None):
    """Several runs overlaid, each in its label's colour (:func:`colour_of` of the keys of
    ``trajs``), thinner in the order drawn (:func:`widths`): top views if the first run turns
    (grey outlines for that run only, so the paths stay readable), else distance against time
    with ``target`` = ``(value m, basis)`` marked at the end time."""
    fig, ax = plt.subplots(figsize=(8, 5.5), layout="constrained")
    first = next(iter(trajs.values()), None)
    turning = first is not None and turns(first)
    for k, ((label, tr), lw) in enumerate(zip(trajs.items(), widths(len(trajs)))):
        if turning:
            draw_outlines(tr, ax, OUTLINES_PER_RUN if k == 0 else 0)
            top_view(tr, ax, label=label, outlines=0, legend=False, lw=lw)
        else:
            distance_time(tr, ax, label=label, legend=False, lw=lw)
    if turning:
        style_key(ax, thesis_marker(first))
    elif target is not None and first is not None:
        mark_target(ax, first.t[-1], *target)
    legend_outside(ax)
    ax.set_title(title, fontsize=10)
    if path is not None:
        save_figure(fig, path)
        plt.close(fig)
    return fig
