"""Matplotlib figures of trajectories: the thesis's figures and better. Never imported by the core.

* :func:`top_view` — CG path and marker trace in the terrain plane, with the robot's outline
  and wheels drawn at intervals and the fitted marker circle;
* :func:`path_3d` — world path over the tilted plane;
* :func:`velocities` — body velocities and yaw rate against time;
* :func:`wheel_loads` — normal loads of the four wheels;
* :func:`summary` — all four in one figure; :func:`compare_paths` — several runs overlaid.

Figures are saved atomically (temporary file, then rename).
"""

from __future__ import annotations

import os
from pathlib import Path

import matplotlib

if os.environ.get("MPLBACKEND") is None:
    matplotlib.use("Agg")

from typing import TYPE_CHECKING

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.patches import Polygon

from . import metrics
from .metrics import MARKER
from .vehicle import atomic_output

if TYPE_CHECKING:
    from .trajectory import Trajectory

WHEEL_COLOURS = ("tab:blue", "tab:orange", "tab:green", "tab:red")


def save_figure(fig, path: str | os.PathLike) -> None:
    """Save ``fig`` to ``path`` atomically; the format follows the extension."""
    with atomic_output(path, suffix=Path(path).suffix or ".png") as tmp:
        fig.savefig(tmp, dpi=130, bbox_inches="tight")


def _outline(cx, cy, yaw, length, width, dx=0.0, dy=0.0):
    """Corners of a length × width rectangle centred at body (dx, dy), placed at (cx, cy, yaw)."""
    hl, hw = length / 2, width / 2
    body = np.array([[hl, hw], [-hl, hw], [-hl, -hw], [hl, -hw]]) + [dx, dy]
    c, s = np.cos(yaw), np.sin(yaw)
    return body @ np.array([[c, s], [-s, c]]) + [cx, cy]


def top_view(traj: Trajectory, ax=None, every: float = 0.5, marker=MARKER, label=None,
             colour="tab:blue", show_circle: bool = True):
    """Top view in terrain-plane coordinates (m): CG path, marker trace, outlines every ``every`` s."""
    if ax is None:
        _, ax = plt.subplots(figsize=(6, 6))
    g = traj.vehicle.geometry
    xy, yaw = traj.plane_xy, traj.heading
    name = label or traj.model
    ax.plot(xy[:, 0], xy[:, 1], color=colour, lw=1.8, label=f"{name}: CG")
    mk = traj.point_path(marker)
    ax.plot(mk[:, 0], mk[:, 1], color=colour, lw=1, ls="--",
            label=f"{name}: marker {abs(marker[0]):.2f} m behind CG")
    times = np.arange(0.0, traj.t[-1] + 1e-9, every) if every > 0 else []
    for tk in times:
        i = int(np.argmin(np.abs(traj.t - tk)))
        body = _outline(xy[i, 0], xy[i, 1], yaw[i], g.body_length, g.body_width,
                        dx=(g.cg_to_front_axle - g.cg_to_rear_axle) / 2)
        ax.add_patch(Polygon(body, closed=True, fill=False, ec=colour, alpha=0.35, lw=0.8))
        for (wx, wy), wc in zip(traj.vehicle.wheel_positions(), WHEEL_COLOURS):
            wheel = _outline(xy[i, 0], xy[i, 1], yaw[i], 2 * g.wheel_radius, g.wheel_width,
                             dx=wx, dy=wy)
            ax.add_patch(Polygon(wheel, closed=True, fc=wc, ec="none", alpha=0.35))
        nose = xy[i] + g.body_length / 2 * np.array([np.cos(yaw[i]), np.sin(yaw[i])])
        ax.plot([xy[i, 0], nose[0]], [xy[i, 1], nose[1]], color=colour, alpha=0.35, lw=0.8)
    if show_circle and len(mk) >= 3 and traj.path_length(marker) > 1.5 * traj.distance():
        c, r, _ = metrics.fit_circle(mk)
        ax.add_patch(matplotlib.patches.Circle(c, r, fill=False, ec=colour, ls=":",
                                               label=f"{name}: marker circle ⌀ {2 * r:.2f} m"))
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x, plane (m)")
    ax.set_ylabel("y, plane (m)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, loc="best")
    return ax


def path_3d(traj: Trajectory, ax=None):
    """World path of the CG (REP-103, z up) over the terrain plane."""
    if ax is None:
        fig = plt.figure(figsize=(6, 5))
        ax = fig.add_subplot(projection="3d")
    p = traj.pose
    ax.plot(p[:, 0], p[:, 1], p[:, 2], color="tab:blue", lw=1.8, label="CG")
    lo, hi = p[:, :2].min(axis=0) - 0.5, p[:, :2].max(axis=0) + 0.5
    gx, gy = np.meshgrid(np.linspace(lo[0], hi[0], 8), np.linspace(lo[1], hi[1], 8))
    n = traj.terrain.rotation()[:, 2]
    gz = -(n[0] * gx + n[1] * gy) / n[2]
    ax.plot_surface(gx, gy, gz, alpha=0.15, color="grey")
    ax.set_xlabel("X (m)")
    ax.set_ylabel("Y (m)")
    ax.set_zlabel("Z (m)")
    ax.set_title(f"slope {traj.terrain.slope_deg:.1f}°", fontsize=9)
    return ax


def velocities(traj: Trajectory, ax=None):
    """Body velocities vx, vy (m/s) and yaw rate wz (rad/s) against time."""
    if ax is None:
        _, ax = plt.subplots(figsize=(6, 3.5))
    v = traj.velocity
    ax.plot(traj.t, v[:, 0], label="vx (m/s)")
    ax.plot(traj.t, v[:, 1], label="vy (m/s)")
    ax.plot(traj.t, v[:, 2], label="wz (rad/s)")
    ax.set_xlabel("t (s)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7)
    return ax


def wheel_loads(traj: Trajectory, ax=None):
    """Normal loads N1..N4 (N) against time; wheel numbering FL, FR, RL, RR."""
    if ax is None:
        _, ax = plt.subplots(figsize=(6, 3.5))
    names = [k for k in ("N1", "N2", "N3", "N4", "Z1", "Z2", "Z3", "Z4") if k in traj.outputs]
    for k, c, lab in zip(names, WHEEL_COLOURS, ("FL", "FR", "RL", "RR")):
        vals = np.abs(traj.outputs[k])
        ax.plot(traj.t, vals, color=c, label=f"{k} {lab}")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("normal load (N)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    return ax


def summary(traj: Trajectory, path: str | os.PathLike | None = None, every: float = 0.5):
    """Top view, 3D path, velocities and wheel loads in one figure."""
    fig = plt.figure(figsize=(12, 9))
    top_view(traj, fig.add_subplot(2, 2, 1), every=every)
    path_3d(traj, fig.add_subplot(2, 2, 2, projection="3d"))
    velocities(traj, fig.add_subplot(2, 2, 3))
    wheel_loads(traj, fig.add_subplot(2, 2, 4))
    fig.suptitle(f"{traj.scenario or 'run'} — model {traj.model}, {traj.t[-1]:.2f} s, "
                 f"distance {traj.distance():.3f} m")
    if path is not None:
        save_figure(fig, path)
        plt.close(fig)
    return fig


def compare_paths(trajs: dict[str, Trajectory], path: str | os.PathLike | None = None,
                  title: str = ""):
    """Several runs' top views overlaid, labelled by the keys of ``trajs`` (robot outlines are
    drawn for the first run only, every second, so the paths stay readable)."""
    fig, ax = plt.subplots(figsize=(7, 7))
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for k, ((label, tr), c) in enumerate(zip(trajs.items(), colours)):
        top_view(tr, ax, every=1.0 if k == 0 else 0.0, colour=c, label=label)
    ax.set_title(title)
    if path is not None:
        save_figure(fig, path)
        plt.close(fig)
    return fig
