"""``skidsteer`` command line: a thin layer over the library.

Exit codes (:mod:`skidsteer.errors`): 0 success; 2 bad input, 3 the simulation failed, 4 an
output or system error, 130 interrupted; each failure a one-line ``error: ...`` on stderr, with
nothing written (``--debug`` shows the traceback).
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from . import vehicle as vehicle_mod
from .vehicle import (
    FIGURE_SUFFIXES,
    ParameterError,
    atomic_write_text,
    check_output,
    load_or_preset,
    save,
)

if TYPE_CHECKING:
    from .scenarios import Scenario


def cmd_scenarios(args) -> int:
    from . import scenarios as _scenarios
    from .physics.terrain import Plane

    print(f"{'name':16s} {'duration':>8s} {'slope':>6s}  inputs / description")
    for s in _scenarios.REGISTRY.values():
        slope = f"{s.terrain.slope_deg:5.1f}°" if isinstance(s.terrain, Plane) else "  3-D "
        print(f"{s.name:16s} {s.duration:7.1f}s {slope}  "
              f"{s.inputs.describe()}")
        print(f"{'':34s}{s.description}")
    return 0


def _summary(traj, sc, thesis_robot: bool) -> str:
    """The run's summary; the thesis's reference figures only where the vehicle is the thesis
    robot (the Pioneer 3-AT preset), never for another robot."""
    from . import scenarios as _scenarios
    from .metrics import MARKER

    f = traj.final
    lines = [
        f"scenario   {traj.scenario}  ({sc.description})",
        f"model      {traj.model}   method {traj.settings['method']}   " + (
            f"{traj.settings['evaluations']} steps" if traj.model == "mujoco" else
            f"rtol {traj.settings['rtol']:g} atol {traj.settings['atol']:g}   "
            f"{traj.settings['evaluations']} RHS evaluations"),
        (f"vehicle    {traj.vehicle.name}   terrain slope {traj.terrain.slope_deg:.2f}° "
        f"uphill {math.degrees(traj.terrain.uphill):.1f}°" if traj.terrain.is_plane else
        f"vehicle    {traj.vehicle.name}   terrain {traj.terrain.describe()}"),
        f"duration   {traj.t[-1]:.3f} s",
        (f"distance   {traj.distance():.4f} m (CG displacement)   path length "
        f"{traj.path_length():.4f} m"),
        (f"final pose x {f['X']:.4f} m  y {f['Y']:.4f} m  z {f['Z']:.4f} m  roll "
        f"{math.degrees(f['roll']):.2f}°  pitch {math.degrees(f['pitch']):.2f}°  yaw "
        f"{math.degrees(f['yaw_world']):.2f}°"),
        (f"final vel  vx {traj.velocity[-1, 0]:.4f} m/s  vy {traj.velocity[-1, 1]:.4f} m/s  "
        f"wz {traj.velocity[-1, 2]:.4f} rad/s"),
    ]
    def metres(v: float, digits: int) -> str:  # a circle's diameter, or why there is none
        return f"{v:.{digits}f} m" if math.isfinite(v) else "no steady circle"

    marker = MARKER if thesis_robot else None
    if traj.path_length() > 1.5 * max(traj.distance(), 1e-9):
        lines.append("circles    " + (f"marker ⌀ {metres(traj.circle_diameter(marker), 4)}   "
                                      if marker else "")
                     + f"CG ⌀ {metres(traj.circle_diameter(), 4)}")
    for e in traj.events:
        lines.append(f"event      {e.kind} at {e.time:.3f} s: {e.detail}")
    if sc.references and not thesis_robot:
        lines.append(f"reference  none: the thesis's figures are for the Pioneer 3-AT preset, "
                     f"not {traj.vehicle.name!r}")
    for ref in sc.references if thesis_robot else ():
        val = _scenarios.QUANTITIES[ref.quantity][1](traj)
        parts = [f"{k} {v:.3f}" for k, v in (("measured", ref.measured), ("MATLAB", ref.matlab),
                                             ("ADAMS", ref.adams)) if v is not None]
        lines.append(f"reference  {ref.quantity}: this run {metres(val, 3)}; thesis "
                     + ", ".join(parts))
    return "\n".join(lines)


def _run_scenario(args) -> Scenario:
    """The scenario ``run`` simulates: the named or file scenario with the command line's
    inputs, terrain and duration in place of its own, or one built from them alone. The
    thesis's references stay only where nothing of the scenario was replaced."""
    from . import scenarios as _scenarios
    from .physics.drive import ConstantTorque, PrescribedSpeed, SpeedCommand
    from .physics.terrain import Plane, load_terrain

    inputs = (ConstantTorque(*args.torque) if args.torque else
              PrescribedSpeed.constant(*args.speed) if args.speed else
              SpeedCommand.constant(*args.pid) if args.pid else None)
    if args.scenario is None:
        if inputs is None:
            raise ParameterError("run: give a scenario, or inputs (--torque, --speed or --pid) "
                                 "and --duration")
        if args.duration is None:
            raise ParameterError("run: --duration is required without a scenario")
        sc = _scenarios.Scenario("command-line", "inputs from the command line", inputs,
                                 args.duration)
    else:
        sc = _scenarios.resolve(args.scenario)
    changes = {}
    if inputs is not None:
        changes["inputs"] = inputs
    if args.terrain is not None:
        if args.slope_deg is not None or args.uphill_deg is not None:
            raise ParameterError("run: --terrain FILE and --slope-deg/--uphill-deg: give one")
        changes["terrain"] = load_terrain(args.terrain)
    elif args.slope_deg is not None or args.uphill_deg is not None:
        base = sc.terrain if isinstance(sc.terrain, Plane) else Plane()
        changes["terrain"] = Plane.from_degrees(
            base.slope_deg if args.slope_deg is None else args.slope_deg,
            math.degrees(base.uphill) if args.uphill_deg is None else args.uphill_deg)
    if args.duration is not None:
        changes["duration"] = args.duration
    if changes:
        what = ", ".join(changes)
        sc = dataclasses.replace(sc, references=(), description=(
            f"{sc.description} ({what} from the command line)" if args.scenario else
            f"{sc.inputs.describe() if 'inputs' not in changes else inputs.describe()}"),
            **changes)
    return sc


def saturation_warnings(traj) -> list[str]:
    """One warning per side whose drive limit cut the command (:meth:`Trajectory.saturation`)."""
    import numpy as np

    out = []
    v = traj.vehicle
    motor = "current_left" in traj.outputs and np.isfinite(traj.outputs["current_left"]).any()
    for side, sat in traj.saturation().items():
        if not sat.any():
            continue
        first = float(traj.t[np.argmax(sat)])
        limit = (f"the DC motor (current limit {v.motor.current_limit:g} A, battery "
                 f"{v.motor.battery_voltage:g} V)" if motor else
                 f"the torque envelope (max_side_torque {v.drive.max_side_torque:g} N*m, "
                 f"no_load_speed {v.drive.no_load_speed:g} m/s)")
        out.append(f"warning: the {side} side's command saturated {limit} from {first:.2f} s, "
                   f"{100 * sat.mean():.0f} % of the run: it got less than it asked for")
    return out


NO_TURN_DEG = 1.0
"""deg: a run whose heading spans less than this did not turn."""


def turn_warnings(traj) -> list[str]:
    """A warning where the sides were commanded differently (a turn) and the heading did not
    move (it spans under :data:`NO_TURN_DEG`), with the reason.

    The reason compares the yaw moment the delivered side torques make, ``(t/2) Δτ / r``
    (``Δτ`` the mean of ``tau_right − tau_left``, N·m; ``t`` the track, ``r`` the wheel
    radius), with the most the tyres' lateral friction can resist about the CG with the
    static loads: the front axle carries ``m g cos α · b/(a+b)`` at arm ``a``, the rear
    ``m g cos α · a/(a+b)`` at arm ``b``, so ``M_res = µ m g cos α · 2ab/(a+b)`` (own
    derivation; an upper bound, since a driven wheel's friction circle leaves it less for
    side force). Where a drive limit cut both sides, that is said first: it gave them nearly
    the same torque.
    """
    import numpy as np

    from .vehicle import STANDARD_GRAVITY

    cmd = np.asarray(traj.inputs, float)
    if traj.input_mode == "hold" or len(cmd) < 2:
        return []
    diff = np.abs(cmd[:, 1] - cmd[:, 0])
    scale = max(float(np.max(np.abs(cmd))), 1e-12)
    span = math.degrees(float(np.ptp(np.unwrap(traj.heading))))
    if float(np.mean(diff)) < 0.05 * scale or span >= NO_TURN_DEG:
        return []
    unit = "N*m" if traj.input_mode == "torque" else "m/s"
    lo, hi = cmd[-1]
    v, g = traj.vehicle, traj.vehicle.geometry
    a, b = g.cg_to_front_axle, g.cg_to_rear_axle
    mu = v.tyre.friction_coefficient
    slope = traj.terrain.slope if traj.terrain.is_plane else 0.0  # 3-D ground: the flat bound
    resist = mu * v.mass.mass * STANDARD_GRAVITY * math.cos(slope) * 2 * a * b / (a + b)
    why = []
    sat = traj.saturation()
    if sat and all(s.mean() > 0.5 for s in sat.values()):
        why.append("both sides saturated their drive limit for most of the run, which gave "
                   "them nearly the same torque")
    tl, tr = traj.outputs.get("tau_left"), traj.outputs.get("tau_right")
    if tl is not None and tr is not None and np.isfinite(tl).all() and np.isfinite(tr).all():
        moment = g.track / 2 * float(np.mean(tr - tl)) / g.wheel_radius
        if abs(moment) < resist:
            why.append(f"the delivered torque difference's yaw moment ({abs(moment):.3g} "
                       f"N*m) never overcame the turning resistance (up to {resist:.3g} N*m: "
                       "µ m g cos(slope) 2ab/(a+b), the tyres' lateral friction about the CG)")
    reason = "; ".join(why) or "the turn did not start"
    return [(f"warning: the sides were commanded {lo:g} and {hi:g} {unit} (a turn), but the "
             f"heading moved {span:.2f}° over the run: {reason}")]


def cmd_run(args) -> int:
    from .simulate import simulate

    check_output(args.output, "--output")
    check_output(args.plot, "--plot", FIGURE_SUFFIXES)
    check_output(args.mcap, "--mcap", (".mcap",))
    check_output(args.rerun, "--rerun", (".rrd",))
    sc = _run_scenario(args)
    vehicle = load_or_preset(args.vehicle)
    from .scenarios import default_model

    model = args.model or default_model(sc)
    traj = simulate(vehicle, sc, model=model, method=args.method,
                    stop_on_liftoff=args.stop_on_liftoff,
                    backend=pick_backend(args.backend, "run", model))
    print(_summary(traj, sc, vehicle == vehicle_mod.pioneer3at()))
    for w in saturation_warnings(traj) + turn_warnings(traj):
        print(w, file=sys.stderr)
    if args.output:
        traj.to_csv(args.output)
        print(f"wrote {args.output}")
    if args.plot:
        traj.plot(args.plot)
        print(f"wrote {args.plot}")
    _watch(traj, args)
    return 0


def _watch(traj, args) -> None:
    """``--mcap`` and ``--rerun``: the run for Foxglove and rerun (:mod:`skidsteer.views.watch`)."""
    from .views import watch

    if args.mcap:
        counts = watch.write_mcap(traj, args.mcap)
        print(f"wrote {args.mcap} ({sum(counts.values())} messages on "
              f"{', '.join(counts)}; open it in Foxglove)")
    if args.rerun:
        watch.log_rerun(traj, args.rerun)
        print(f"wrote {args.rerun} (open it with `rerun {args.rerun}`)")


def _add_watch_options(parser) -> None:
    parser.add_argument("--mcap", metavar="FILE", help="the run as MCAP for Foxglove (pose as a "
                        "transform tree, footprint, terrain, wheel loads and forces; .mcap)")
    parser.add_argument("--rerun", metavar="FILE", help="the run as a rerun recording (.rrd; "
                        "extra skidsteer[watch])")


def cmd_validate(args) -> int:
    from . import scenarios as _scenarios
    from .progress import Steps
    from .simulate import SimulationError
    from .workflows import validate

    check_output(args.output, "--output")
    vehicle = load_or_preset(args.vehicle)
    variants = args.models.split(",") if args.models is not None else list(validate.VARIANTS)
    for label in variants:
        validate.variant(vehicle, label)  # rejects unknown labels before any work
    if args.plot:
        if Path(args.plot).exists() and not Path(args.plot).is_dir():
            raise ParameterError(f"--plot = {args.plot!r}: is a file; it names the directory "
                                 "the figures are written into (created if needed)")
        Path(args.plot).mkdir(parents=True, exist_ok=True)
    trajectories: dict = {}
    with Steps("validation") as steps:
        rows = validate.validation_rows(vehicle, models=variants, trajectories=trajectories,
                                        progress=steps)
        preds = validate.predictive(vehicle, progress=steps) if args.predict else None
    if args.output == "-":
        print(validate.to_json(rows, preds))
    else:
        print(validate.format_table(rows))
        if preds is not None:
            print()
            print(validate.format_predictions(preds))
        if args.output:
            atomic_write_text(args.output, validate.to_json(rows, preds) + "\n")
            print(f"wrote {args.output}")
    if args.plot:
        from .views import plots

        out = Path(args.plot) / "validation.png"
        validate.figure(rows, out)
        print(f"wrote {out}")
        for run, results in trajectories.items():
            trajs = {k: t for k, t in results.items() if not isinstance(t, SimulationError)}
            out = Path(args.plot) / f"{run}.png"
            target = next(((r.target, r.basis) for r in rows
                           if r.run == run and r.quantity == "distance"), None)
            plots.compare_paths(trajs, out, title=_scenarios.get(run).description,
                                target=target)
            print(f"wrote {out}")
            for label, t in trajs.items():
                out = Path(args.plot) / f"{run}-{label.replace(':', '-')}.png"
                plots.summary(t, out)
                print(f"wrote {out}")
    return 0


def cmd_calibrate(args) -> int:
    from .workflows import calibrate as calibrate_mod

    def progress(k, res):
        print(f"  simulation set {k}: residuals " + " ".join(f"{100 * v:+.2f}%" for v in res),
              file=sys.stderr)

    if args.refit_preset:
        given = [o for o, v in (("--fit", args.fit), ("--on", args.on), ("--output", args.output),
                                ("--vehicle", args.vehicle), ("--law", args.law)) if v]
        if given:
            raise ParameterError(f"--refit-preset: {given[0]} cannot be combined with it (it "
                                 "fits what the file's comments say, in the file itself)")
        for fit in calibrate_mod.refit_preset(args.refit_preset, progress=progress):
            print(fit.report())
            print()
        print(f"updated {args.refit_preset}")
        return 0
    for option, value in (("--fit", args.fit), ("--on", args.on), ("--output", args.output)):
        if not value:
            raise ParameterError(f"calibrate: {option} is required (or use --refit-preset)")
    check_output(args.output, "--output")
    vehicle = load_or_preset(args.vehicle)
    if args.law:
        vehicle = vehicle.with_changes(**{"contact.law": args.law})
    names = [n for n in args.fit.split(",") if n]
    runs = [r for r in args.on.split(",") if r]
    fit = calibrate_mod.calibrate(vehicle, names, runs, model=args.model, progress=progress,
                                  backend=args.backend)
    print(fit.report())
    save(fit.vehicle, args.output)
    print(f"wrote {args.output}")
    return 0


def cmd_vehicle_template(args) -> int:
    check_output(args.output, "--output")
    like = load_or_preset(args.like)
    atomic_write_text(args.output, vehicle_mod.template(like))
    print(f"wrote {args.output} (the values of {like.name!r}: replace each with your robot's, "
          f"then `skidsteer vehicle check {args.output}`)")
    return 0


def cmd_vehicle_check(args) -> int:
    vehicle, problems, filled = vehicle_mod.check(args.file)
    if problems:
        print(f"{args.file}: {len(problems)} problem{'s' * (len(problems) > 1)}")
        for p in problems:
            print(f"  {p}")
        raise ParameterError(f"{args.file}: {len(problems)} problem"
                             f"{'s' * (len(problems) > 1)} (listed above)")
    print(f"{args.file}: ok, vehicle {vehicle.name!r}")
    for f in filled:
        print(f"  {f}")
    missing = [t for t in ("contact", "motor") if getattr(vehicle, t) is None]
    if missing:
        print(f"  no [{'], ['.join(missing)}]: the slip model cannot run it (coulomb can)")
    return 0


def cmd_vehicle_inertia(args) -> int:
    out = args.output or args.file
    check_output(out, "--output")
    data = vehicle_mod.read_toml(args.file, "vehicle")
    if isinstance(data.get("mass"), dict):  # the moments to estimate may be absent or bad
        data["mass"] = {**data["mass"], "ixx": 1.0, "iyy": 1.0, "izz": 1.0}
    vehicle = vehicle_mod.from_dict(data, source=args.file)
    values = vehicle_mod.estimate_inertia(vehicle.mass.mass, vehicle.geometry, args.wheel_mass)
    text = Path(args.file).read_text(encoding="utf-8")
    new = vehicle_mod.write_inertia(text, values, args.wheel_mass)
    import tomllib

    vehicle_mod.from_dict(tomllib.loads(new), source=out)  # stays valid
    for n, v in zip(("ixx", "iyy", "izz"), values):
        print(f"mass.{n} = {v:.4g} kg*m^2 (estimate)")
    atomic_write_text(out, new)
    print(f"wrote {out}")
    return 0


def pick_backend(requested: str, command: str, model: str | None = None) -> str:
    """The backend ``--backend auto`` (the default) means, said on stdout (the run's summary,
    not a warning) where there was a choice.

    ``track`` runs hundreds of short integrations, so the compiled backend pays for numba's
    one-off compilation (about 20 s of CPU on an empty cache) where numba is installed: the
    lemniscate takes 53-130 s compiled against over 600 s on scipy (docs/performance.md). A
    single ``run`` is a few seconds on scipy, less than that compilation, so ``run`` stays
    on scipy and says how to ask for compiled. The unicycle plant has nothing to compile.
    """
    import importlib.util

    if requested != "auto":
        return requested
    numba = importlib.util.find_spec("numba") is not None
    if command == "track" and numba and model != "unicycle":
        print("backend    compiled (auto: numba is installed, and the closed loop's many "
              "short runs pay for its one-off compilation; --backend scipy for the "
              "reference)")
        return "compiled"
    if numba and command == "run" and model == "body3d":
        print("backend    compiled (auto: body3d's stiff contacts take 10,000s of evaluations "
              "a simulated second, minutes in plain Python; --backend scipy for the reference)")
        return "compiled"
    if numba and command == "run":
        print("backend    scipy (auto: one run costs less than numba's one-off compilation; "
              "--backend compiled pays for long or repeated runs)")
    return "scipy"


VEHICLE_HELP = ("vehicle TOML file or preset name (" + ", ".join(vehicle_mod.PRESETS)
                + "; default pioneer3at)")


def cmd_track(args) -> int:
    """``skidsteer track``: one closed-loop tracking run (:func:`skidsteer.control.track`)."""
    import json

    from .control.track import track
    from .progress import Steps

    check_output(args.output, "--output")
    check_output(args.plot, "--plot", FIGURE_SUFFIXES)
    check_output(args.mcap, "--mcap", (".mcap",))
    check_output(args.rerun, "--rerun", (".rrd",))
    backend = pick_backend(args.backend, "track", args.model)
    with Steps("closed loop") as steps:
        res = track(args.path, args.controller, internal_model=args.internal_model,
                    model=args.model, slope_deg=args.slope_deg, uphill_deg=args.uphill_deg,
                    speed=args.speed, duration=args.duration,
                    vehicle=load_or_preset(args.vehicle), backend=backend, rate=args.rate,
                    wheel_mode="speed" if args.imposed else "pid", progress=steps,
                    retime=args.retime, mismatch=args.mismatch, estimator=args.estimator,
                    feedforward=not args.no_feedforward,
                    plant_vehicle=load_or_preset(args.plant_vehicle) if args.plant_vehicle
                    else None)
    m = res.metrics()
    s = res.settings
    print(f"track      {res.path} with {res.controller}"
          + (f" (internal model {s['internal_model']})" if s["internal_model"] else "")
          + f" on {res.model}, {res.terrain.slope_deg:g}° slope, {s['rate_hz']:g} Hz"
          + (", rim speeds imposed" if res.mode == "speed" else ""))
    print(f"speed      asked {m['asked_speed_m_s']:g} m/s, mean {m['mean_speed_m_s']:.3f} m/s, "
          f"max {m['max_speed_m_s']:.3f} m/s; chi {s['chi']:.3f}")
    print(f"steady     from {m['steady_state_from_s']:.1f} s ({m['steady_state_rule']})")
    print(f"position   RMS {100 * m['rms_position_error_m']:.2f} cm   max "
          f"{100 * m['max_position_error_m']:.2f} cm")
    print(f"heading    RMS {math.degrees(m['rms_heading_error_rad']):.2f}°   max "
          f"{math.degrees(m['max_heading_error_rad']):.2f}°")
    print(f"effort     RMS {m['control_effort_rms']:.3f} ({m['control_effort_unit']})")
    if "solve_time_ms" in m:
        st = m["solve_time_ms"]
        print(f"MPC solve  median {st['median']:.2f} ms   max {st['max']:.2f} ms per step; "
              f"{m['failed_solves']} failed")
    for seg in m["infeasible_segments"]:
        print(f"infeasible {seg['kind']}: s {seg['s_from_m']:.2f}-{seg['s_to_m']:.2f} m of "
              f"{seg['path_length_m']:.2f} m " + ", ".join(
                  f"{k} {v:.3g}" for k, v in seg.items() if isinstance(v, float)
                  and k not in ("s_from_m", "s_to_m", "path_length_m")))
    if args.output:
        atomic_write_text(args.output, json.dumps({**m, "settings": {
            k: v for k, v in s.items() if isinstance(v, (int, float, str, type(None)))}},
            indent=2) + "\n")
        print(f"wrote {args.output}")
    if args.plot:
        from .control.plot import tracking

        tracking(res, args.plot)
        print(f"wrote {args.plot}")
    if args.mcap or args.rerun:
        from .views.watch import from_tracking

        _watch(from_tracking(res), args)
    return 0


def _add_scenarios(sub) -> None:
    s = sub.add_parser("scenarios", help=COMMANDS["scenarios"])
    s.set_defaults(func=cmd_scenarios)


def _add_run(sub) -> None:
    from .backends import BACKENDS
    from .models import MODELS

    r = sub.add_parser("run", help=COMMANDS["run"],
                       description="Simulate a built-in or file scenario, or inputs given "
                       "here; print a summary, warn where a drive limit cut the command.")
    r.add_argument("scenario", nargs="?", help="built-in scenario name or a scenario TOML "
                   "file (optional with --torque/--speed/--pid and --duration)")
    r.add_argument("--vehicle", help=VEHICLE_HELP)
    r.add_argument("--model", choices=sorted(MODELS),
                   help="coulomb (the thesis's chapter 3), slip (wheel spin, friction laws, DC "
                   "motor), thesis-listing (the appendix code as printed) or body3d (the 6-DOF "
                   "body on any ground); default: the scenario's, else body3d off a plane, "
                   "else coulomb")
    r.add_argument("--backend", default="auto", choices=("auto", *BACKENDS),
                   help="auto (default: scipy for one run, saying why), scipy (the reference), "
                   "compiled (numba: any model) or mujoco (the multibody cross-check)")
    r.add_argument("--method", help="scipy: RK45, DOP853, LSODA, Radau, ... or RK4; compiled: "
                   "RK45, ROS, ode45 or RK4 (default: the model's)")
    r.add_argument("--duration", type=float, metavar="S",
                   help="simulated time, s (default: the scenario's)")
    r.add_argument("--slope-deg", type=float, metavar="DEG",
                   help="terrain slope, degrees (default: the scenario's, else flat)")
    r.add_argument("--uphill-deg", type=float, metavar="DEG",
                   help="azimuth of the uphill direction from plane x, degrees (default: the "
                   "scenario's, else 0)")
    r.add_argument("--terrain", metavar="FILE", help="a TOML file with a [terrain] table "
                   "(heightmap, step, ramp, bumps, friction map: docs/terrain.md) in place of "
                   "the scenario's")
    inputs = r.add_mutually_exclusive_group()
    inputs.add_argument("--torque", type=float, nargs=2, metavar=("L", "R"),
                        help="constant side torques left, right, N*m")
    inputs.add_argument("--speed", type=float, nargs=2, metavar=("L", "R"),
                        help="prescribed rim speeds left, right, m/s (an ideal speed source, "
                        "as the thesis drove ADAMS)")
    inputs.add_argument("--pid", type=float, nargs=2, metavar=("L", "R"),
                        help="rim speeds left, right, m/s, tracked by the PI wheel-speed loop "
                        "through the motor limits")
    r.add_argument("-o", "--output", "--csv", metavar="FILE",
                   help="trajectory CSV to write (header: name [unit])")
    r.add_argument("--plot", metavar="FILE", help="summary figure to write (PNG, PDF or SVG)")
    r.add_argument("--stop-on-liftoff", action="store_true",
                   help="end the run when a wheel's load reaches zero")
    _add_watch_options(r)
    r.set_defaults(func=cmd_run)


def _add_validate(sub) -> None:
    v = sub.add_parser("validate", help=COMMANDS["validate"],
                       description="Every model against what the thesis measured, each target "
                       "with its basis (measured, inferred, published-model); the table, "
                       "optionally as JSON, and the figures.")
    v.add_argument("--vehicle", help=VEHICLE_HELP)
    v.add_argument("--models", help="comma-separated model variants (default all: coulomb, "
                   "thesis-listing, slip:friction-circle, slip:anisotropic, "
                   "slip:shear-displacement)")
    v.add_argument("--predict", action="store_true",
                   help="also calibrate the slip model on each subset of the measured runs "
                   "and predict the held-out ones (a few minutes)")
    v.add_argument("-o", "--output", "--json", metavar="FILE",
                   help="the table as JSON to write ('-': JSON on stdout, no table)")
    v.add_argument("--plots", "--plot", dest="plot", metavar="DIR",
                   help="directory (created if needed) to write the validation, path and "
                   "summary figures into")
    v.set_defaults(func=cmd_validate)


def _add_calibrate(sub) -> None:
    from .backends import ODE_BACKENDS
    from .models import MODELS

    c = sub.add_parser("calibrate", help=COMMANDS["calibrate"],
                       description="Multi-start least squares in ln p; prints each fitted value "
                       "with its 95% interval (from the assumed uncertainty of each run), the "
                       "correlations and the sensitivities, and writes the fitted vehicle.")
    c.add_argument("--fit", help="comma-separated parameters (at most one per run), e.g. "
                   "no_load_speed_motor,stall_torque,lateral_friction")
    c.add_argument("--on", help="comma-separated runs: built-in measured runs (straight, "
                   "curve, incline) or scenario TOML files, each with one [[reference]] giving "
                   "quantity, measured and sigma")
    c.add_argument("--vehicle", help="starting vehicle: " + VEHICLE_HELP)
    c.add_argument("--model", default="slip", choices=sorted(MODELS),
                   help="model the fit simulates (default slip)")
    c.add_argument("--law", choices=vehicle_mod.CONTACT_LAWS,
                   help="contact law of the slip model (default: the vehicle's)")
    c.add_argument("--backend", default="scipy", choices=ODE_BACKENDS,
                   help="backend of every simulation of the fit (default scipy, the "
                   "reference; compiled: numba, 20-30x faster)")
    c.add_argument("-o", "--output", metavar="FILE", help="fitted vehicle TOML to write")
    c.add_argument("--refit-preset", metavar="FILE",
                   help="re-fit the calibrated values of this vehicle file in place, keeping "
                   "its comments (in a clone of the repository, the shipped preset is "
                   "src/skidsteer/data/pioneer3at.toml)")
    c.set_defaults(func=cmd_calibrate)


def _add_vehicle(sub) -> None:
    ve = sub.add_parser("vehicle", help=COMMANDS["vehicle"])
    vsub = ve.add_subparsers(dest="vehicle_command", required=True)
    t = vsub.add_parser("template", help="write a vehicle file with every key, its unit and a "
                        "comment, filled with a preset's values")
    t.add_argument("--like", default="pioneer3at",
                   help="preset (" + ", ".join(vehicle_mod.PRESETS) + ") or vehicle file whose "
                   "values fill the template (default pioneer3at)")
    t.add_argument("-o", "--output", required=True, metavar="FILE",
                   help="vehicle TOML file to write")
    t.set_defaults(func=cmd_vehicle_template)
    k = vsub.add_parser("check", help="list every problem of a vehicle file at once, and the "
                        "defaults it would get")
    k.add_argument("file", help="vehicle TOML file")
    k.set_defaults(func=cmd_vehicle_check)
    i = vsub.add_parser("inertia", help="estimate ixx, iyy, izz as a box plus four wheels and "
                        "write them into the file, marked as estimates")
    i.add_argument("file", help="vehicle TOML file (mass, geometry and body box read from it)")
    i.add_argument("--wheel-mass", type=float, required=True, metavar="KG",
                   help="mass of one wheel, kg (the rest of the mass is the body box)")
    i.add_argument("-o", "--output", metavar="FILE",
                   help="vehicle TOML file to write (default: the input file itself)")
    i.set_defaults(func=cmd_vehicle_inertia)


def _add_track(sub) -> None:
    from .control import CONTROLLERS, INTERNAL_MODELS
    from .models import MODELS

    k = sub.add_parser("track", help=COMMANDS["track"])
    k.add_argument("path", help="line, circle, lemniscate, square, or a waypoint CSV (x,y in m)")
    k.add_argument("--controller", default="kanayama", choices=CONTROLLERS,
                   help="tracking controller (default kanayama; docs/control.md)")
    k.add_argument("--internal-model", choices=INTERNAL_MODELS,
                   help="the MPC's internal model (default dynamic)")
    k.add_argument("--model", default="slip", choices=sorted(MODELS) + ["unicycle"],
                   help="the plant driven (default slip; unicycle: perfect rolling)")
    k.add_argument("--slope-deg", type=float, default=0.0, metavar="DEG",
                   help="terrain slope, degrees (default 0)")
    k.add_argument("--uphill-deg", type=float, default=90.0, metavar="DEG",
                   help="uphill azimuth, degrees from plane x (default 90: across the paths)")
    k.add_argument("--speed", type=float, default=0.5, metavar="M/S",
                   help="requested cruise speed, m/s (default 0.5)")
    k.add_argument("--duration", type=float, metavar="S",
                   help="simulated time, s (default two laps' time, or the open path's end)")
    k.add_argument("--rate", type=float, default=10.0, metavar="HZ",
                   help="controller rate, Hz (default 10)")
    k.add_argument("--imposed", action="store_true",
                   help="impose the commanded rim speeds (the thesis's ADAMS drive, no motor "
                   "limit) instead of the vehicle's PI wheel loop")
    k.add_argument("--retime", action="store_true",
                   help="follow the path rather than the clock: the reference waits for a robot "
                   "that falls behind (docs/control.md)")
    k.add_argument("--mismatch", type=float, default=1.0, metavar="FACTOR",
                   help="multiply the plant's friction coefficients by FACTOR; the controller "
                   "keeps the vehicle's own (default 1)")
    k.add_argument("--plant-vehicle", metavar="FILE",
                   help="vehicle TOML file (or preset) the plant runs, while the controller "
                   "keeps --vehicle's")
    k.add_argument("--estimator", action="store_true",
                   help="controllers see the ICR EKF's estimate (wheel odometry, gyro, pose "
                   "fix), not the true state")
    k.add_argument("--no-feedforward", action="store_true",
                   help="kinematic laws without the steady-turn feed-forward (sideslip and rim "
                   "speeds of the model's steady turns along the path; docs/control.md)")
    k.add_argument("--backend", default="auto", choices=("auto", "scipy", "compiled", "mujoco"),
                   help="the plant's backend: auto (default: compiled where numba is "
                   "installed, else scipy), scipy, compiled, or mujoco (the multibody model, "
                   "extra skidsteer[mujoco])")
    k.add_argument("--vehicle", help=VEHICLE_HELP)
    k.add_argument("--plot", metavar="FILE", help="tracking figure to write (PNG, PDF or SVG)")
    k.add_argument("-o", "--output", "--json", metavar="FILE",
                   help="the tracking metrics and settings as JSON to write")
    _add_watch_options(k)
    k.set_defaults(func=cmd_track)


def _module_cli(module: str, name: str = "add_cli"):
    """``skidsteer.<module>.<name>(subparsers)``, the parser of a command, imported when
    called (those of the workflows live in :mod:`skidsteer.workflows.cli`)."""
    def add(sub) -> None:
        import importlib

        getattr(importlib.import_module(f".{module}", __package__), name)(sub)
    return add


COMMANDS = {
    # name: the one-line help `skidsteer --help` lists (checked against each sub-command's
    # own by tests/test_cli_startup.py)
    "scenarios": "list the built-in scenarios",
    "run": "simulate a scenario and print a summary",
    "validate": "our models against what the thesis measured (each target with its basis)",
    "calibrate": "fit unmeasured parameters to the measured runs",
    "vehicle": "write, check and complete a vehicle file",
    "track": "closed-loop path tracking: a controller drives a model along a reference path",
    "identify": "identify vehicle parameters from lab experiments",
    "export": "write the vehicle as MJCF (MuJoCo) or URDF",
    "compare": "analytic model vs MuJoCo on one scenario (with MuJoCo's sensitivity band), "
               "or --turns",
    "report": "write the validation as one self-contained HTML page",
    "sweep": "Monte Carlo over parameter uncertainty (resumable)",
    "logs": "real robot drive logs: fit, predict, cross-validate (BorealTC, CSV, ROS bags)",
}

_add_compare = _module_cli("workflows.cli", "add_compare")  # export and compare
BUILDERS = {
    "scenarios": _add_scenarios, "run": _add_run, "validate": _add_validate,
    "calibrate": _add_calibrate, "vehicle": _add_vehicle, "track": _add_track,
    "identify": _module_cli("workflows.cli", "add_identify"), "export": _add_compare,
    "compare": _add_compare, "report": _module_cli("workflows.cli", "add_report"),
    "sweep": _module_cli("workflows.cli", "add_sweep"), "logs": _module_cli("workflows.cli", "add_logs"),
}
"""Who registers each sub-command's parser (compare's add_cli registers export too)."""


def _command_word(argv) -> str | None:
    return next((a for a in argv if not a.startswith("-")), None)


def build_parser(argv: list[str] | None = None) -> argparse.ArgumentParser:
    """The command line's parser.

    With ``argv``, only the sub-command it names is built in full (its module imported); the
    others are listed by name and one-line help, so that ``skidsteer --help``, ``--version``
    and ``skidsteer COMMAND --help`` import nothing they do not show
    (``benchmarks/bench_startup.py``). Without, every sub-command is built.
    """
    from . import __version__

    p = argparse.ArgumentParser(
        prog="skidsteer", description="Dynamics of skid-steered wheeled robots: simulate, "
        "validate against the thesis, calibrate, fit to drive logs, track paths.",
        epilog="skidsteer COMMAND --help describes a command's options; docs/ the rest.")
    p.add_argument("--version", action="version", version=f"skidsteer {__version__}",
                   help="print the version and exit")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")
    wanted = None if argv is None else _command_word(argv)
    built = set()
    for name, add in BUILDERS.items():  # an unknown word builds all, for argparse's message
        everything = argv is None or (wanted is not None and wanted not in BUILDERS)
        if (everything or name == wanted) and add not in built:
            add(sub)
            built.add(add)
    for name in BUILDERS:
        if name not in sub.choices:
            sub.add_parser(name, help=COMMANDS[name])
    _vocabulary(p)
    return p


METAVARS = {"--output": "FILE", "--plot": "FILE", "--map": "FILE", "--slope-deg": "DEG",
            "--uphill-deg": "DEG", "--duration": "S", "--window": "S", "--chunk": "N",
            "--max-windows": "N", "--seed": "N", "--monte-carlo": "N"}
"""One name for each kind of value in every sub-command's usage line (docs/getting-started.md:
files FILE, directories DIR, degrees DEG, seconds S, counts N), where the option names none."""


def _vocabulary(parser: argparse.ArgumentParser) -> None:
    """Every sub-command as the documentation speaks of it: its one-line help as its
    description where it has none (so that ``skidsteer COMMAND --help`` says what it does),
    and :data:`METAVARS` for the values of options that name no metavar of their own."""
    for a in parser._actions:
        name = next((o for o in a.option_strings if o in METAVARS), None)
        if name and a.metavar is None and a.choices is None and a.nargs != 0:
            a.metavar = METAVARS[name]
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            helps = {a.dest: a.help for a in action._choices_actions}
            for name, sub in action.choices.items():
                if sub.description is None and helps.get(name):
                    sub.description = helps[name][0].upper() + helps[name][1:] + "."
                _vocabulary(sub)


def main(argv: list[str] | None = None) -> int:
    """Run the command line; exit codes and the one-line errors: :mod:`skidsteer.errors`."""
    from .errors import run

    argv = list(sys.argv[1:] if argv is None else argv)
    return run(lambda: build_parser(argv), argv)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
