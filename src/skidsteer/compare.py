"""Analytic model vs MuJoCo multibody model on one scenario, and the ``export`` / ``compare``
command-line sub-commands.

:func:`compare` runs :func:`skidsteer.simulate.simulate` (the corrected Coulomb model) and
:func:`skidsteer.mujoco_backend.simulate_mujoco` on the same vehicle and scenario and measures
their differences in the terrain-plane frame (m, rad, N): end position, final heading, the
distance between the two CG paths at equal times, and the wheel loads.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass

import numpy as np

from . import scenarios as _scenarios
from .simulate import simulate
from .terrain import Plane
from .trajectory import Trajectory
from .vehicle import ParameterError, Vehicle, check_output, load_or_preset, pioneer3at


@dataclass(frozen=True)
class ComparisonResult:
    """Both runs of one scenario and their differences (terrain-plane frame, SI).

    Attributes
    ----------
    scenario : str
    analytic, mujoco : Trajectory
        The corrected Coulomb model's run and the MuJoCo run, sampled on the same times.
    end_position_error : float
        Distance between the two final CG positions, m.
    heading_error : float
        Final heading, MuJoCo minus analytic, rad, wrapped to (−π, π].
    path_deviation : np.ndarray
        (N,) distance between the CG positions at each common sample time, m.
    load_error : np.ndarray
        (4,) time-mean of |N_mujoco − N_analytic| per wheel (FL, FR, RL, RR), N.
    """

    scenario: str
    analytic: Trajectory
    mujoco: Trajectory
    end_position_error: float
    heading_error: float
    path_deviation: np.ndarray
    load_error: np.ndarray

    @property
    def max_path_deviation(self) -> float:
        """Largest CG path deviation, m."""
        return float(self.path_deviation.max())

    @property
    def rms_path_deviation(self) -> float:
        """Root-mean-square CG path deviation over the run, m."""
        return float(np.sqrt(np.mean(self.path_deviation ** 2)))

    def quantities(self) -> dict[str, tuple[float, float]]:
        """Scenario quantities (:data:`skidsteer.scenarios.QUANTITIES`) as (analytic, mujoco)."""
        names = ["distance", "path_length"]
        if self.analytic.path_length() > 1.5 * max(self.analytic.distance(), 1e-9) or \
                self.mujoco.path_length() > 1.5 * max(self.mujoco.distance(), 1e-9):
            names += ["marker_circle_diameter", "cg_circle_diameter"]
        return {n: (_scenarios.QUANTITIES[n][1](self.analytic),
                    _scenarios.QUANTITIES[n][1](self.mujoco)) for n in names}

    def format_report(self) -> str:
        """Plain-text report: quantities side by side, then the differences."""
        a, m = self.analytic, self.mujoco
        lines = [f"scenario {self.scenario}: analytic (coulomb) vs mujoco, {a.t[-1]:.2f} s",
                 f"{'quantity':26s} {'analytic':>10s} {'mujoco':>10s} {'diff':>9s}"]
        for name, (va, vm) in self.quantities().items():
            rel = f"{(vm - va) / va:+.1%}" if va else "—"
            lines.append(f"{name + ' (m)':26s} {va:10.3f} {vm:10.3f} {rel:>9s}")
        lines += [
            f"{'final heading (rad)':26s} {a.heading[-1]:10.3f} {m.heading[-1]:10.3f}",
            f"{'final vx (m/s)':26s} {a.velocity[-1, 0]:10.3f} {m.velocity[-1, 0]:10.3f}",
            f"{'final wz (rad/s)':26s} {a.velocity[-1, 2]:10.3f} {m.velocity[-1, 2]:10.3f}",
            f"end position difference    {self.end_position_error:.4f} m",
            f"heading difference         {self.heading_error:+.4f} rad",
            (f"CG path deviation          max {self.max_path_deviation:.4f} m, "
            f"rms {self.rms_path_deviation:.4f} m"),
            "mean |load difference|     " + ", ".join(
                f"N{i + 1} {e:.1f} N" for i, e in enumerate(self.load_error)),
        ]
        for tr in (a, m):
            lines += [f"event ({tr.model})       {e.kind} at {e.time:.3f} s: {e.detail}"
                      for e in tr.events[:5]]
        return "\n".join(lines)

    def plot(self, path: str | os.PathLike):
        """Figure: both top views overlaid, path deviation and wheel loads against time."""
        import matplotlib.pyplot as plt

        from . import plots

        fig = plt.figure(figsize=(13, 6))
        ax = fig.add_subplot(1, 2, 1)
        plots.top_view(self.analytic, ax, every=1.0, colour="tab:blue", label="CG (coulomb)")
        plots.top_view(self.mujoco, ax, every=1.0, colour="tab:red", label="CG (mujoco)")
        ax.set_title(f"{self.scenario}: top view, plane frame")
        ax2 = fig.add_subplot(2, 2, 2)
        ax2.plot(self.analytic.t, self.path_deviation, color="k")
        ax2.set_ylabel("CG path deviation (m)")
        ax2.grid(True, alpha=0.3)
        ax3 = fig.add_subplot(2, 2, 4, sharex=ax2)
        for i, c in enumerate(plots.WHEEL_COLOURS):
            k = f"N{i + 1}"
            ax3.plot(self.analytic.t, self.analytic.outputs[k], color=c, label=f"{k} coulomb")
            ax3.plot(self.mujoco.t, self.mujoco.outputs[k], color=c, ls=":", label=f"{k} mujoco")
        ax3.set_xlabel("t (s)")
        ax3.set_ylabel("normal load (N)")
        ax3.grid(True, alpha=0.3)
        ax3.legend(fontsize=6, ncol=2)
        plots.save_figure(fig, path)
        plt.close(fig)
        return fig


def compare(vehicle: Vehicle | None, scenario: _scenarios.Scenario | str, *,
            output_dt: float = 0.01) -> ComparisonResult:
    """Run the analytic and the MuJoCo model on ``scenario`` and measure their differences."""
    from .mujoco_backend import simulate_mujoco

    vehicle = vehicle or pioneer3at()
    sc = _scenarios.resolve(scenario) if isinstance(scenario, str) else scenario
    if sc is None:
        raise ParameterError("scenario: give a scenario or its name")
    an = simulate(vehicle, sc, output_dt=output_dt)
    mj = simulate_mujoco(vehicle, sc, output_dt=output_dt)
    n = min(len(an.t), len(mj.t))  # equal grids unless the analytic run stopped early
    if not np.allclose(an.t[:n], mj.t[:n], atol=1e-9):
        raise ParameterError("compare: the two runs are not sampled on the same times")
    dev = np.linalg.norm(an.plane_xy[:n] - mj.plane_xy[:n], axis=1)
    dpsi = math.remainder(float(mj.heading[n - 1] - an.heading[n - 1]), math.tau)
    loads = np.array([np.mean(np.abs(mj.outputs[f"N{i}"][:n] - an.outputs[f"N{i}"][:n]))
                      for i in range(1, 5)])
    return ComparisonResult(sc.name, an, mj, float(dev[-1]), dpsi, dev, loads)


# --------------------------------------------------------------------------------------------
# command line

def cmd_export(args) -> int:
    """``skidsteer export``: write the vehicle as MJCF or URDF."""
    from . import export

    check_output(args.output, "-o")
    terrain = Plane.from_degrees(args.slope_deg)
    export.write(load_or_preset(args.vehicle), args.format, args.output, terrain=terrain)
    print(f"wrote {args.output}")
    return 0


def cmd_compare(args) -> int:
    """``skidsteer compare``: analytic vs MuJoCo on one scenario."""
    if args.plot:
        check_output(args.plot, "--plot")
    result = compare(load_or_preset(args.vehicle), args.scenario)
    print(result.format_report())
    if args.plot:
        result.plot(args.plot)
        print(f"wrote {args.plot}")
    return 0


def add_cli(subparsers) -> None:
    """Register the ``export`` and ``compare`` sub-commands on an argparse sub-parser set."""
    e = subparsers.add_parser("export", help="write the vehicle as MJCF (MuJoCo) or URDF")
    e.add_argument("--format", required=True, choices=("mjcf", "urdf"))
    e.add_argument("--vehicle", help="vehicle TOML file (default: the Pioneer 3-AT preset)")
    e.add_argument("--slope-deg", type=float, default=0.0,
                   help="tilt the MJCF ground plane by this slope, degrees (uphill along x)")
    e.add_argument("-o", "--output", required=True, help="output file")
    e.set_defaults(func=cmd_export)

    c = subparsers.add_parser("compare", help="analytic model vs MuJoCo on one scenario")
    c.add_argument("scenario", help="built-in scenario name or a scenario TOML file")
    c.add_argument("--vehicle", help="vehicle TOML file (default: the Pioneer 3-AT preset)")
    c.add_argument("--plot", help="write a comparison figure (PNG, PDF or SVG)")
    c.set_defaults(func=cmd_compare)


__all__ = ["ComparisonResult", "add_cli", "compare"]
