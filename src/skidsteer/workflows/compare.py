"""Analytic models vs the MuJoCo multibody model, and the ``export`` / ``compare`` sub-commands.

* :func:`compare` runs an analytic model (:func:`skidsteer.simulate.simulate`, ``coulomb`` or
  ``slip``) and :func:`skidsteer.backends.mujoco.simulate_mujoco` with the matching drive law
  (:data:`DRIVE_FOR_MODEL`) on the same vehicle and scenario, and measures their differences
  in the terrain-plane frame (m, rad, N): end position, final heading, the distance between
  the two CG paths at equal times, and the wheel loads.
* :func:`sensitivity_band` reruns the MuJoCo side with its numerical contact settings moved
  (:data:`BAND_VARIANTS`) and reports the min–max of each quantity: how far MuJoCo's answer
  depends on settings rather than physics.
* :func:`steady_turns` drives both ``slip`` (contact law ``friction-circle``) and MuJoCo at
  prescribed wheel speeds over a range of speed ratios and compares the steady yaw rate,
  turning radius and wheel loads (``skidsteer compare --turns``; the table in docs/mujoco.md is
  its output).
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass

import numpy as np

from .. import scenarios as _scenarios
from ..backends.mujoco import DRIVE_FOR_MODEL, drive_for
from ..physics.drive import PrescribedSpeed, SpeedCommand
from ..physics.terrain import Plane, load_terrain
from ..simulate import simulate
from ..trajectory import Trajectory
from ..vehicle import (
    FIGURE_SUFFIXES,
    ParameterError,
    Vehicle,
    check_output,
    load_or_preset,
    pioneer3at,
)


@dataclass(frozen=True)
class ComparisonResult:
    """Both runs of one scenario and their differences (terrain-plane frame, SI).

    Attributes
    ----------
    scenario : str
    analytic, mujoco : Trajectory
        The analytic model's run and the MuJoCo run, sampled on the same times.
    end_position_error : float
        Distance between the two final CG positions, m.
    heading_error : float
        Final heading, MuJoCo minus analytic, rad, wrapped to (−π, π].
    path_deviation : np.ndarray
        (N,) distance between the CG positions at each common sample time, m.
    load_error : np.ndarray
        (4,) time-mean of |N_mujoco − N_analytic| per wheel (FL, FR, RL, RR), N.
    model : str
        The analytic model (``"coulomb"`` or ``"slip"``); MuJoCo ran its drive law.
    """

    scenario: str
    analytic: Trajectory
    mujoco: Trajectory
    end_position_error: float
    heading_error: float
    path_deviation: np.ndarray
    load_error: np.ndarray
    model: str = "coulomb"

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
        names = _quantity_names(self.analytic, self.mujoco)
        return {n: (_scenarios.QUANTITIES[n][1](self.analytic),
                    _scenarios.QUANTITIES[n][1](self.mujoco)) for n in names}

    def format_report(self) -> str:
        """Plain-text report: quantities side by side, then the differences."""
        a, m = self.analytic, self.mujoco
        law = (f", {a.vehicle.contact.law}" if self.model != "coulomb" and a.vehicle.contact
               else "")
        lines = [(f"scenario {self.scenario}: analytic ({self.model}{law}) vs mujoco "
                 f"({m.settings['drive']}), {a.t[-1]:.2f} s"),
                 f"{'quantity':26s} {'analytic':>10s} {'mujoco':>10s} {'diff':>9s}"]
        for name, (va, vm) in self.quantities().items():
            rel = f"{(vm - va) / va:+.1%}" if va and math.isfinite(va + vm) else "—"
            lines.append(f"{name + ' (m)':26s} {_figure(va, 10)} {_figure(vm, 10)} {rel:>9s}")
        if not a.terrain.is_plane:
            lines += [f"{'final z (m)':26s} {a.pose[-1, 2]:10.3f} {m.pose[-1, 2]:10.3f}",
                      (f"{'max |pitch| (rad)':26s} {np.abs(a.pose[:, 4]).max():10.3f} "
                       f"{np.abs(m.pose[:, 4]).max():10.3f}")]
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

    def plot(self, path: str | os.PathLike | None = None):
        """Figure: where both runs go (top view) or how far they get (distance against time,
        for a run that does not turn), the CG path deviation, and each wheel's load.

        MuJoCo's contact loads chatter from step to step (on the curve with the slip drive, 90 %
        of the samples lie within ±9 N of their running mean, docs/figures/make.py). The rule
        that keeps them from hiding the analytic lines: the analytic load on top (lw 2), MuJoCo's raw load thin and
        70 % transparent beneath, and its running mean over :data:`LOAD_WINDOW` (the comparable
        figure) in between. Saved if ``path`` is given.
        """
        import matplotlib.pyplot as plt
        from scipy.ndimage import uniform_filter1d

        from ..views import plots

        a_label = plots.label_of(self.analytic)
        dt = float(np.median(np.diff(self.mujoco.t))) if len(self.mujoco.t) > 1 else 1.0
        n = max(1, round(LOAD_WINDOW / dt))
        fig, ax = plt.subplot_mosaic([["path", "dev", "dev"], ["path", "N1", "N2"],
                                      ["path", "N3", "N4"]], figsize=(14, 8),
                                     layout="constrained", width_ratios=[1.6, 1, 1])
        if plots.turns(self.analytic) or plots.turns(self.mujoco):
            plots.draw_outlines(self.analytic, ax["path"])
            plots.top_view(self.analytic, ax["path"], label=a_label, outlines=0, legend=False,
                           lw=2.2)
            plots.top_view(self.mujoco, ax["path"], label="mujoco", outlines=0, legend=False,
                           lw=1.2)
            plots.style_key(ax["path"], plots.thesis_marker(self.analytic))
            ax["path"].set_title(f"{self.scenario}: top view, plane frame "
                                 f"(outlines: {a_label})", fontsize=10)
        else:
            plots.distance_time(self.analytic, ax["path"], label=a_label, legend=False, lw=2.2)
            plots.distance_time(self.mujoco, ax["path"], label="mujoco", legend=False, lw=1.2)
            ax["path"].set_title(f"{self.scenario}: distance against time", fontsize=10)
        ax["dev"].plot(self.analytic.t, self.path_deviation, color="k", lw=1.2,
                       label="_deviation")
        ax["dev"].set_xlabel("t (s)")
        ax["dev"].set_ylabel("CG path deviation,\nmujoco − analytic (m)")
        ax["dev"].grid(True, alpha=0.3)
        for i, wheel in enumerate(plots.WHEEL_NAMES):
            k, axk = f"N{i + 1}", ax[f"N{i + 1}"]
            raw = self.mujoco.outputs[k]
            axk.plot(self.mujoco.t, raw, color=plots.colour_of("mujoco"), lw=0.5, alpha=0.3,
                     zorder=2, label="mujoco loads, raw (thin)")
            axk.plot(self.mujoco.t, uniform_filter1d(raw, n, mode="nearest"),
                     color=plots.colour_of("mujoco"), lw=1.4, zorder=2.5,
                     label=f"mujoco loads, {LOAD_WINDOW:g} s running mean")
            axk.plot(self.analytic.t, self.analytic.outputs[k], color=plots.colour_of(a_label),
                     lw=2.0, zorder=3, label=a_label)
            axk.set_title(f"{k}, {wheel} wheel", fontsize=9)
            axk.set_xlabel("t (s)")
            axk.set_ylabel("normal load (N)")
            axk.grid(True, alpha=0.3)
        handles, labels = ax["path"].get_legend_handles_labels()
        h2, l2 = ax["N1"].get_legend_handles_labels()
        fig.legend(*plots.unique_handles(handles + h2, labels + l2),
                   loc="outside lower center", ncol=4,
                   fontsize=8, frameon=False)
        if path is not None:
            plots.save_figure(fig, path)
            plt.close(fig)
        return fig


LOAD_WINDOW = 0.25
"""Width (s) of the running mean of MuJoCo's wheel loads in :meth:`ComparisonResult.plot`:
25 samples at the 0.01 s output step, long against its sample-to-sample chatter, short against
the runs (4-5 s) and close to the analytic loads' settling at the start (about 0.5 s)."""


def _quantity_names(*runs: Trajectory) -> list[str]:
    names = ["distance", "path_length"]
    if any(tr.path_length() > 1.5 * max(tr.distance(), 1e-9) for tr in runs):
        names += ["marker_circle_diameter", "cg_circle_diameter"]
    return names


def _resolve(vehicle, scenario):
    vehicle = vehicle or pioneer3at()
    sc = _scenarios.resolve(scenario) if isinstance(scenario, str) else scenario
    if sc is None:
        raise ParameterError("scenario: give a scenario or its name")
    return vehicle, sc


def like_mujoco(vehicle: Vehicle) -> Vehicle:
    """``vehicle`` with the isotropic friction circle (MuJoCo's cone) as its slip-model law."""
    if vehicle.contact is None or vehicle.contact.law == "friction-circle":
        return vehicle
    return vehicle.with_changes(**{"contact.law": "friction-circle"})


def compare(vehicle: Vehicle | None, scenario: _scenarios.Scenario | str, *,
            model: str = "coulomb", output_dt: float = 0.01) -> ComparisonResult:
    """Run an analytic model and MuJoCo (its matching drive, :data:`DRIVE_FOR_MODEL`) on
    ``scenario`` and measure their differences.

    Any model through the protocol whose MuJoCo drive law is known
    (:func:`skidsteer.backends.mujoco.drive_for`), on any ground MuJoCo takes (a plane, or a
    height field: :func:`skidsteer.views.export.hfield_of`). Like for like: MuJoCo's contact is an
    isotropic friction cone (one µ, elliptic), so a model with the slip model's drive and tyre
    laws (``drive = "motor"``) runs with ``contact.law = "friction-circle"`` (isotropic µ)
    whatever the vehicle's law; the calibrated anisotropic preset (µ_y = 0.588 < µ) would
    otherwise be set against MuJoCo's µ both ways. ``coulomb`` is isotropic already."""
    from ..backends.mujoco import simulate_mujoco

    drive = drive_for(model)
    vehicle, sc = _resolve(vehicle, scenario)
    an = simulate(like_mujoco(vehicle) if drive == "motor" else vehicle, sc, model=model,
                  output_dt=output_dt)
    mj = simulate_mujoco(vehicle, sc, output_dt=output_dt, drive=drive)
    n = min(len(an.t), len(mj.t))  # equal grids unless the analytic run stopped early
    if not np.allclose(an.t[:n], mj.t[:n], atol=1e-9):
        raise ParameterError("compare: the two runs are not sampled on the same times")
    dev = np.linalg.norm(an.plane_xy[:n] - mj.plane_xy[:n], axis=1)
    dpsi = math.remainder(float(mj.heading[n - 1] - an.heading[n - 1]), math.tau)
    loads = np.array([np.mean(np.abs(mj.outputs[f"N{i}"][:n] - an.outputs[f"N{i}"][:n]))
                      for i in range(1, 5)])
    return ComparisonResult(sc.name, an, mj, float(dev[-1]), dpsi, dev, loads, model)


# --------------------------------------------------------------------------------------------
# sensitivity of the MuJoCo answer to its numerical settings

def band_variants(base=None) -> dict:
    """The settings of :func:`sensitivity_band`: name → :class:`~skidsteer.views.export.
    ContactSettings`. Each moves one numerical setting by a factor of two either way (the
    impedance ratio from the documented 10 to MuJoCo's default 1): time step, impratio,
    contact time constant ``solref[0]``."""
    import dataclasses

    from ..views.export import ContactSettings

    b = base or ContactSettings()
    tc, damping = b.solref
    return {
        "documented": b,
        "timestep/2": dataclasses.replace(b, timestep=b.timestep / 2),
        "timestep*2": dataclasses.replace(b, timestep=b.timestep * 2),
        "impratio 1": dataclasses.replace(b, impratio=1.0),
        "solref/2": dataclasses.replace(b, solref=(tc / 2, damping)),
        "solref*2": dataclasses.replace(b, solref=(tc * 2, damping)),
    }


BAND_VARIANTS = tuple(band_variants())
"""Names of the :func:`sensitivity_band` runs, the documented setting first."""


@dataclass(frozen=True)
class SensitivityBand:
    """MuJoCo's answer under each setting of :func:`band_variants`.

    Attributes
    ----------
    scenario, drive : str
    values : dict[str, dict[str, float]]
        quantity → {variant name → value}; quantities in m (distance, path length, circle
        diameters; on ground other than a plane also ``final_z``, the CG's world z at the end)
        and rad (``final_heading``; off a plane ``max_abs_pitch``).
    """

    scenario: str
    drive: str
    values: dict[str, dict[str, float]]

    def band(self, quantity: str) -> tuple[float, float]:
        """(min, max) of ``quantity`` over all variants."""
        v = list(self.values[quantity].values())
        return min(v), max(v)

    def format_report(self) -> str:
        lines = [f"MuJoCo sensitivity band ({self.scenario}, drive {self.drive}): min–max over "
                 + ", ".join(BAND_VARIANTS),
                 f"{'quantity':26s} {'documented':>10s} {'min':>9s} {'max':>9s} {'spread':>8s}"]
        for q, per in self.values.items():
            lo, hi = self.band(q)
            base = per["documented"]
            spread = (f"{(hi - lo) / abs(base):.1%}" if abs(base) >= 0.01
                      and math.isfinite(base + lo + hi) else "—")
            lines.append(f"{q:26s} {_figure(base, 10)} {_figure(lo, 9)} {_figure(hi, 9)} "
                         f"{spread:>8s}")
        worst = {q: max(per, key=lambda k, per=per: abs(per[k] - per["documented"]))
                 for q, per in self.values.items()}
        lines.append("largest move from: " + ", ".join(f"{q} {k}" for q, k in worst.items()))
        return "\n".join(lines)


def sensitivity_band(vehicle: Vehicle | None, scenario: _scenarios.Scenario | str, *,
                     drive: str = "motor", base=None) -> SensitivityBand:
    """Rerun ``scenario`` in MuJoCo under each of :func:`band_variants` (six runs, about 3 s for
    a 5 s scenario) and collect its quantities: distance, path length, the circle diameters
    where the path turns, and the final heading."""
    from ..backends.mujoco import simulate_mujoco

    vehicle, sc = _resolve(vehicle, scenario)
    runs = {name: simulate_mujoco(vehicle, sc, drive=drive, contact=cs, output_dt=0.01)
            for name, cs in band_variants(base).items()}
    names = _quantity_names(*runs.values())
    values = {n: {k: float(_scenarios.QUANTITIES[n][1](tr)) for k, tr in runs.items()}
              for n in names}
    values["final_heading"] = {k: float(tr.heading[-1]) for k, tr in runs.items()}
    if not sc.terrain.is_plane:  # on 3-D ground: how high it got and how far it pitched
        values["final_z"] = {k: float(tr.pose[-1, 2]) for k, tr in runs.items()}
        values["max_abs_pitch"] = {k: float(np.abs(tr.pose[:, 4]).max())
                                   for k, tr in runs.items()}
    return SensitivityBand(sc.name, drive, values)


# --------------------------------------------------------------------------------------------
# steady turns

TURN_RATIOS = (-1.0, -0.5, 0.0, 0.5, 2.0, 3.0)
"""Speed ratios v_R/v_L of :func:`steady_turns` (v_R/v_L = 1 drives straight: no turn)."""

TURN_DURATION = 6.0
"""s: length of each steady-turn run."""

TURN_DISCARD = 3.0
"""s: the start of each run discarded as transient. Both models reach their steady yaw rate
within about 1 s from rest (the wheel speeds are prescribed, so only the body's own
yaw and sideslip settle, on a time scale ``Izz/(µ N t²)``-short); 3 s leaves a wide margin,
and :attr:`TurnRow.unsteady` (the std of the yaw rate over the kept part) checks it."""


@dataclass(frozen=True)
class TurnRow:
    """One speed ratio of :func:`steady_turns`: means over the steady part of each run.

    Attributes
    ----------
    ratio : float
        v_R/v_L. v_left, v_right : float, prescribed rim speeds, m/s.
    yaw_rate : dict[str, float]
        ``{"slip": …, "mujoco": …}``, rad/s (about the plane normal, + left).
    radius : dict[str, float]
        Turning radius of the CG, ``|v_CG| / |wz|``, m.
    loads : dict[str, np.ndarray]
        (4,) mean wheel loads N1..N4 (FL, FR, RL, RR), N.
    unsteady : float
        Largest std of the yaw rate over the kept part, either model, rad/s.
    """

    ratio: float
    v_left: float
    v_right: float
    yaw_rate: dict[str, float]
    radius: dict[str, float]
    loads: dict[str, np.ndarray]
    unsteady: float

    @property
    def yaw_rate_error(self) -> float:
        """MuJoCo's yaw rate relative to slip's, (mujoco − slip)/|slip|."""
        s, m = self.yaw_rate["slip"], self.yaw_rate["mujoco"]
        return (m - s) / abs(s)

    @property
    def radius_error(self) -> float:
        """MuJoCo's turning radius relative to slip's."""
        s, m = self.radius["slip"], self.radius["mujoco"]
        return (m - s) / s


def steady_turns(vehicle: Vehicle | None = None, ratios=TURN_RATIOS, *, v_left: float = 0.3,
                 duration: float = TURN_DURATION, discard: float = TURN_DISCARD,
                 terrain: Plane | None = None) -> list[TurnRow]:
    """Steady turns at prescribed wheel speeds (v_L = ``v_left``, v_R = ratio · v_L, m/s):
    ``slip`` with contact law ``friction-circle`` (the friction circle MuJoCo's elliptic cone
    is) against MuJoCo, both ideal speed sources, from rest; means over ``t ≥ discard``
    (:data:`TURN_DISCARD`). One command regenerates the table: ``skidsteer compare --turns``."""
    from ..backends.mujoco import simulate_mujoco

    vehicle = vehicle or pioneer3at()
    if vehicle.contact is None:
        raise ParameterError(f"vehicle {vehicle.name!r}: has no [contact] table, which the "
                             "slip model needs")
    if not 0 <= discard < duration:
        raise ParameterError(f"discard = {discard!r} s: must be in [0, duration = {duration} s)")
    circle = like_mujoco(vehicle)
    rows = []
    for ratio in ratios:
        if ratio == 1:
            raise ParameterError("ratios: v_R/v_L = 1 drives straight, there is no turn")
        speeds = PrescribedSpeed.constant(v_left, ratio * v_left)
        runs = {"slip": simulate(circle, inputs=speeds, terrain=terrain, duration=duration,
                                 model="slip"),
                "mujoco": simulate_mujoco(circle, inputs=speeds, terrain=terrain,
                                          duration=duration)}
        wz, radius, loads, spread = {}, {}, {}, 0.0
        for k, tr in runs.items():
            sel = tr.t >= discard
            w = tr.velocity[sel, 2]
            speed = np.hypot(tr.velocity[sel, 0], tr.velocity[sel, 1])
            wz[k] = float(w.mean())
            radius[k] = float(speed.mean() / abs(w.mean()))
            loads[k] = np.array([tr.outputs[f"N{i}"][sel].mean() for i in range(1, 5)])
            spread = max(spread, float(w.std()))
        rows.append(TurnRow(float(ratio), v_left, ratio * v_left, wz, radius, loads, spread))
    return rows


def format_turns(rows: list[TurnRow]) -> str:
    """Markdown table of :func:`steady_turns` (the one in docs/mujoco.md)."""
    lines = [
        ("| v_R/v_L | yaw rate slip (rad/s) | yaw rate MuJoCo | diff | radius slip (m) "
        "| radius MuJoCo | diff | N1..N4 slip (N) | N1..N4 MuJoCo (N) |"),
        "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(
            f"| {r.ratio:g} | {r.yaw_rate['slip']:.4f} | {r.yaw_rate['mujoco']:.4f} | "
            f"{r.yaw_rate_error:+.1%} | {r.radius['slip']:.4f} | {r.radius['mujoco']:.4f} | "
            f"{r.radius_error:+.1%} | " + " ".join(f"{x:.1f}" for x in r.loads["slip"])
            + " | " + " ".join(f"{x:.1f}" for x in r.loads["mujoco"]) + " |")
    return "\n".join(lines)


# --------------------------------------------------------------------------------------------
# the climbable sill in MuJoCo

SILL_RUN_UP = 0.1
"""m: gap between the front wheels and the sill's face at the start."""


def sill_run(vehicle: Vehicle, height: float, speed: float) -> tuple[bool, Trajectory]:
    """MuJoCo's robot driven straight by its PI wheel-speed loop at ``speed`` (m/s, both sides)
    against a ledge of ``height`` (m; :class:`~skidsteer.physics.terrain.Step`, 80° face, edge radius
    min(1 cm, 0.4 h)) starting :data:`SILL_RUN_UP` before it. It has climbed when, at the end,
    its rear axle is 2 cm past the face and its CG ``cg_height + h`` high (within 1 cm). The run
    lasts until it could have gone ``SILL_RUN_UP`` + wheelbase + 0.3 m at ``speed``, plus 2 s."""
    from ..backends.mujoco import simulate_mujoco
    from ..physics.terrain import Step

    g = vehicle.geometry
    face = g.cg_to_front_axle + g.wheel_radius + SILL_RUN_UP
    step = Step(height, distance=face, edge_radius=min(0.01, 0.4 * height))
    reach = SILL_RUN_UP + g.wheelbase + 0.3
    tr = simulate_mujoco(vehicle, inputs=SpeedCommand.constant(speed, speed), terrain=step,
                         duration=reach / speed + 2.0,
                         extent=(-1.0, face + reach + 2.5 * speed + 1.0, -1.0, 1.0))
    x, z = tr.pose[-1, 0], tr.pose[-1, 2]
    climbed = x - g.cg_to_rear_axle > face + 0.02 and z > g.cg_height + height - 0.01
    return bool(climbed), tr


def largest_sill(vehicle: Vehicle, speed: float, low: float, high: float,
                 resolution: float = 0.0025, progress=None) -> tuple[float, float]:
    """Bisection of :func:`sill_run` between a ledge ``low`` that is climbed and one ``high``
    that is not (m; both checked): returns (largest climbed, smallest not climbed), their gap
    at most ``resolution`` (m)."""
    steps = 2 + max(0, math.ceil(math.log2((high - low) / resolution)))
    done = 0

    def run(h):
        nonlocal done
        if progress:
            progress(done, steps, f"ledge {100 * h:.2f} cm at {speed:g} m/s")
        ok = sill_run(vehicle, h, speed)[0]
        done += 1
        return ok

    if not run(low):
        raise ParameterError(f"low = {low} m: not climbed at {speed} m/s; give a lower one")
    if run(high):
        raise ParameterError(f"high = {high} m: climbed at {speed} m/s; give a higher one")
    while high - low > resolution:
        mid = (low + high) / 2
        low, high = (mid, high) if run(mid) else (low, mid)
    if progress:
        progress(steps, steps, "done")
    return low, high


# --------------------------------------------------------------------------------------------
# command line

def cmd_export(args) -> int:
    """``skidsteer export``: write the vehicle as MJCF or URDF."""
    from ..views import export

    check_output(args.output, "--output")
    if args.terrain and args.slope_deg:
        raise ParameterError("export: --terrain FILE and --slope-deg: give one")
    terrain = load_terrain(args.terrain) if args.terrain else Plane.from_degrees(args.slope_deg)
    export.write(load_or_preset(args.vehicle), args.format, args.output, terrain=terrain,
                 extent=args.extent)
    print(f"wrote {args.output}")
    return 0


def cmd_compare(args) -> int:
    """``skidsteer compare``: analytic vs MuJoCo on one scenario, with MuJoCo's sensitivity
    band; ``--turns``: the steady-turn table."""
    vehicle = load_or_preset(args.vehicle)
    if args.turns:
        if args.scenario or args.output:
            raise ParameterError("--turns: runs its own turns; give no scenario or --output")
        print(f"steady turns at prescribed wheel speeds, v_L = 0.3 m/s, {TURN_DURATION:g} s "
              f"runs, means over t >= {TURN_DISCARD:g} s: slip (friction-circle) vs MuJoCo")
        print(format_turns(steady_turns(vehicle)))
        return 0
    if not args.scenario:
        raise ParameterError("compare: give a scenario name (or --turns)")
    check_output(args.output, "--output", FIGURE_SUFFIXES)
    result = compare(vehicle, args.scenario, model=args.model)
    print(result.format_report())
    if not args.no_band:
        print(sensitivity_band(vehicle, args.scenario,
                               drive=drive_for(args.model)).format_report())
    if args.output:
        result.plot(args.output)
        print(f"wrote {args.output}")
    return 0


def _figure(value: float, width: int) -> str:
    """A quantity to 3 decimals, or ``no circle`` where the run has none (NaN: no steady
    part to fit, :meth:`skidsteer.trajectory.Trajectory.circle_diameter`)."""
    return f"{value:{width}.3f}" if math.isfinite(value) else f"{'no circle':>{width}s}"


__all__ = ["BAND_VARIANTS", "DRIVE_FOR_MODEL", "TURN_RATIOS", "ComparisonResult",
           "SensitivityBand", "TurnRow", "band_variants", "compare", "format_turns",
           "sensitivity_band", "steady_turns"]
