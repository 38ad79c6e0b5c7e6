"""Figure of a closed-loop run (:func:`tracking`): the reference and the driven path with the
robot's outline drawn at intervals, position and heading errors against time (steady-state
part shaded), and the commands against their limits. Saved atomically
(:func:`skidsteer.views.plots.save_figure`)."""

from __future__ import annotations

import os

import numpy as np

from ..views.plots import _outline, plt, save_figure
from .paths import speed_limit


def tracking(res, path: str | os.PathLike | None = None, every: float = 2.0, title=None):
    """Four panels (see the module docstring); returns the figure, saved to ``path`` if
    given. ``res`` is a :class:`~skidsteer.control.loop.TrackingResult`."""
    fig, axes = plt.subplots(2, 2, figsize=(12, 9))
    ax = axes[0, 0]
    g = res.vehicle.geometry
    ax.plot(res.reference[:, 0], res.reference[:, 1], color="k", ls="--", lw=1,
            label="reference")
    ax.plot(res.xy[:, 0], res.xy[:, 1], color="tab:blue", lw=1.5, label="driven (CG)")
    for tk in np.arange(0.0, res.t[-1] + 1e-9, every):
        i = int(np.argmin(np.abs(res.t - tk)))
        body = _outline(res.xy[i, 0], res.xy[i, 1], res.heading[i], g.body_length,
                        g.body_width, dx=(g.cg_to_front_axle - g.cg_to_rear_axle) / 2)
        ax.fill(body[:, 0], body[:, 1], fill=False, ec="tab:blue", alpha=0.35, lw=0.7)
        ax.plot([res.xy[i, 0], res.reference[i, 0]], [res.xy[i, 1], res.reference[i, 1]],
                color="tab:red", lw=0.6, alpha=0.6)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x, plane (m)")
    ax.set_ylabel("y, plane (m)")
    ax.set_title(f"path (outlines every {every:g} s; red: error to the reference point)",
                 fontsize=9)
    ax.legend(fontsize=8)
    ax.grid(True, alpha=0.3)

    ax = axes[0, 1]
    ax.plot(res.t, 100 * res.position_error, label="position error (cm)")
    ax.plot(res.t, np.degrees(res.heading_error), label="heading error (°)")
    ax.axvspan(res.steady_from, res.t[-1], color="tab:green", alpha=0.08,
               label="steady state (after the first lap)")
    ax.set_xlabel("t (s)")
    ax.set_title("tracking errors", fontsize=9)
    ax.legend(fontsize=8)
    ax.grid(True, alpha=0.3)

    ax = axes[1, 0]
    u_max = speed_limit(res.vehicle)
    ax.plot(res.t, res.inputs[:, 0], label="left", color="tab:blue")
    ax.plot(res.t, res.inputs[:, 1], label="right", color="tab:orange")
    if res.mode in ("pid", "speed"):
        r = g.wheel_radius
        ax.plot(res.t, res.wheel_speeds[:, 0] * r, color="tab:blue", lw=0.7, ls=":",
                label="left, delivered")
        ax.plot(res.t, res.wheel_speeds[:, 1] * r, color="tab:orange", lw=0.7, ls=":",
                label="right, delivered")
        for sgn in (1, -1):
            ax.axhline(sgn * u_max, color="k", ls="--", lw=0.8)
        ax.set_ylabel("rim speed command (m/s)")
    else:
        tmax = res.vehicle.drive.max_side_torque
        for sgn in (1, -1):
            ax.axhline(sgn * tmax, color="k", ls="--", lw=0.8)
        ax.set_ylabel("side torque command (N·m)")
    ax.set_xlabel("t (s)")
    ax.set_title("wheel commands (dashed: the vehicle's limits)", fontsize=9)
    ax.legend(fontsize=8)
    ax.grid(True, alpha=0.3)

    ax = axes[1, 1]
    if np.all(np.isfinite(res.torques)):
        ax.plot(res.t, res.torques[:, 0], label="left", color="tab:blue")
        ax.plot(res.t, res.torques[:, 1], label="right", color="tab:orange")
        tmax = res.vehicle.drive.max_side_torque
        for sgn in (1, -1):
            ax.axhline(sgn * tmax, color="k", ls="--", lw=0.8, label=None)
        ax.set_ylabel("delivered side torque (N·m)")
        ax.set_title("delivered torques (dashed: ±max_side_torque)", fontsize=9)
    else:
        ax.plot(res.t, res.controls[:, 0], label="command a")
        ax.plot(res.t, res.controls[:, 1], label="command b")
        ax.set_title(f"controller output ({res.command})", fontsize=9)
    ax.set_xlabel("t (s)")
    ax.legend(fontsize=8)
    ax.grid(True, alpha=0.3)
    fig.suptitle(title or f"{res.controller} on {res.model}, {res.path}, "
                 f"{res.terrain.slope_deg:g}° slope", fontsize=11)
    fig.tight_layout()
    if path is not None:
        save_figure(fig, path)
        plt.close(fig)
    return fig
