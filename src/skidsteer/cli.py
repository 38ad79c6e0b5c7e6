"""``skidsteer`` command line: a thin layer over the library.

Exit codes (:mod:`skidsteer.errors`): 0 success; 2 bad input, 3 the simulation failed, 4 an
output or system error, 130 interrupted; each failure a one-line ``error: ...`` on stderr, with
nothing written (``--debug`` shows the traceback).
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from . import scenarios as _scenarios
from .metrics import MARKER
from .simulate import BACKENDS, MODELS, SimulationError, simulate
from .vehicle import (
    FIGURE_SUFFIXES,
    ParameterError,
    atomic_write_text,
    check_output,
    load_or_preset,
    save,
)


def cmd_scenarios(args) -> int:
    print(f"{'name':16s} {'duration':>8s} {'slope':>6s}  inputs / description")
    for s in _scenarios.REGISTRY.values():
        print(f"{s.name:16s} {s.duration:7.1f}s {s.terrain.slope_deg:5.1f}°  "
              f"{s.inputs.describe()}")
        print(f"{'':34s}{s.description}")
    return 0


def _summary(traj, sc) -> str:
    f = traj.final
    lines = [
        f"scenario   {traj.scenario}  ({sc.description})",
        f"model      {traj.model}   method {traj.settings['method']}   " + (
            f"{traj.settings['evaluations']} steps" if traj.model == "mujoco" else
            f"rtol {traj.settings['rtol']:g} atol {traj.settings['atol']:g}   "
            f"{traj.settings['evaluations']} RHS evaluations"),
        (f"vehicle    {traj.vehicle.name}   terrain slope {traj.terrain.slope_deg:.2f}° "
        f"uphill {math.degrees(traj.terrain.uphill):.1f}°"),
        f"duration   {traj.t[-1]:.3f} s",
        (f"distance   {traj.distance():.4f} m (CG displacement)   path length "
        f"{traj.path_length():.4f} m"),
        (f"final pose x {f['X']:.4f} m  y {f['Y']:.4f} m  z {f['Z']:.4f} m  roll "
        f"{math.degrees(f['roll']):.2f}°  pitch {math.degrees(f['pitch']):.2f}°  yaw "
        f"{math.degrees(f['yaw_world']):.2f}°"),
        (f"final vel  vx {traj.velocity[-1, 0]:.4f} m/s  vy {traj.velocity[-1, 1]:.4f} m/s  "
        f"wz {traj.velocity[-1, 2]:.4f} rad/s"),
    ]
    if traj.path_length() > 1.5 * max(traj.distance(), 1e-9):
        lines.append(f"circles    marker ⌀ {traj.circle_diameter(MARKER):.4f} m   "
                     f"CG ⌀ {traj.circle_diameter():.4f} m")
    for e in traj.events:
        lines.append(f"event      {e.kind} at {e.time:.3f} s: {e.detail}")
    for ref in sc.references:
        val = _scenarios.QUANTITIES[ref.quantity][1](traj)
        parts = [f"{k} {v:.3f}" for k, v in (("measured", ref.measured), ("MATLAB", ref.matlab),
                                             ("ADAMS", ref.adams)) if v is not None]
        lines.append(f"reference  {ref.quantity}: this run {val:.3f} m; thesis " + ", ".join(parts))
    return "\n".join(lines)


def cmd_run(args) -> int:
    check_output(args.csv, "--csv")
    check_output(args.plot, "--plot", FIGURE_SUFFIXES)
    sc = _scenarios.resolve(args.scenario)
    vehicle = load_or_preset(args.vehicle)
    traj = simulate(vehicle, sc, model=args.model, method=args.method, duration=args.duration,
                    stop_on_liftoff=args.stop_on_liftoff, backend=args.backend)
    print(_summary(traj, sc))
    if args.csv:
        traj.to_csv(args.csv)
        print(f"wrote {args.csv}")
    if args.plot:
        traj.plot(args.plot)
        print(f"wrote {args.plot}")
    return 0


def cmd_validate(args) -> int:
    from . import validate

    check_output(args.json, "--json")
    vehicle = load_or_preset(args.vehicle)
    variants = args.models.split(",") if args.models else list(validate.VARIANTS)
    for label in variants:
        validate.variant(vehicle, label)  # rejects unknown labels before any work
    if args.plots:
        Path(args.plots).mkdir(parents=True, exist_ok=True)
    trajectories: dict = {}
    rows = validate.validation_rows(vehicle, models=variants, trajectories=trajectories)
    preds = None
    if args.predict:
        preds = validate.predictive(vehicle, progress=lambda msg: print(msg, file=sys.stderr))
    if args.json == "-":
        print(validate.to_json(rows, preds))
    else:
        print(validate.format_table(rows))
        if preds is not None:
            print()
            print(validate.format_predictions(preds))
        if args.json:
            atomic_write_text(args.json, validate.to_json(rows, preds) + "\n")
            print(f"wrote {args.json}")
    if args.plots:
        from . import plots

        for run, results in trajectories.items():
            trajs = {k: t for k, t in results.items() if not isinstance(t, SimulationError)}
            out = Path(args.plots) / f"{run}.png"
            plots.compare_paths(trajs, out, title=_scenarios.get(run).description)
            print(f"wrote {out}")
            for label, t in trajs.items():
                plots.summary(t, Path(args.plots) / f"{run}-{label.replace(':', '-')}.png")
    return 0


def cmd_calibrate(args) -> int:
    from . import calibrate

    def progress(k, res):
        print(f"  simulation set {k}: residuals " + " ".join(f"{100 * v:+.2f}%" for v in res),
              file=sys.stderr)

    if args.refit_preset:
        given = [o for o, v in (("--fit", args.fit), ("--on", args.on), ("--output", args.output),
                                ("--vehicle", args.vehicle), ("--law", args.law)) if v]
        if given:
            raise ParameterError(f"--refit-preset: {given[0]} cannot be combined with it (it "
                                 "fits what the file's comments say, in the file itself)")
        for fit in calibrate.refit_preset(args.refit_preset, progress=progress):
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
    fit = calibrate.calibrate(vehicle, names, runs, model=args.model, progress=progress)
    print(fit.report())
    save(fit.vehicle, args.output)
    print(f"wrote {args.output}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="skidsteer", description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="command", required=True)

    s = sub.add_parser("scenarios", help="list the built-in scenarios")
    s.set_defaults(func=cmd_scenarios)

    r = sub.add_parser("run", help="simulate a scenario and print a summary")
    r.add_argument("scenario", help="built-in scenario name or a scenario TOML file")
    r.add_argument("--vehicle", help="vehicle TOML file (default: the Pioneer 3-AT preset)")
    r.add_argument("--model", default="coulomb", choices=sorted(MODELS))
    r.add_argument("--backend", default="scipy", choices=BACKENDS,
                   help="scipy (the reference, default), compiled (numba: any model) or mujoco "
                   "(the multibody cross-check)")
    r.add_argument("--method", help="scipy: RK45, DOP853, LSODA, Radau, ... or RK4; compiled: "
                   "RK45, ROS, ode45 or RK4 (default: the model's)")
    r.add_argument("--duration", type=float, help="override the scenario's duration, s")
    r.add_argument("--csv", help="write the trajectory as CSV")
    r.add_argument("--plot", help="write a summary figure (PNG, PDF or SVG)")
    r.add_argument("--stop-on-liftoff", action="store_true",
                   help="end the run when a wheel's load reaches zero")
    r.set_defaults(func=cmd_run)

    v = sub.add_parser("validate", help="our models against what the thesis measured (each "
                       "target with its basis; docs/validation.md)")
    v.add_argument("--vehicle", help="vehicle TOML file (default: the Pioneer 3-AT preset)")
    v.add_argument("--models", help="comma-separated model variants (default all: coulomb, "
                   "thesis-listing, slip:friction-circle, slip:anisotropic, "
                   "slip:shear-displacement)")
    v.add_argument("--predict", action="store_true",
                   help="also calibrate the slip model on each subset of the measured runs "
                   "and predict the held-out ones (a few minutes)")
    v.add_argument("--json", help="also write the table as JSON to this file ('-': stdout only)")
    v.add_argument("--plots", help="directory (created if needed) to write path and summary figures into")
    v.set_defaults(func=cmd_validate)

    c = sub.add_parser("calibrate", help="fit unmeasured parameters to the measured runs",
                       description="Multi-start least squares in ln p; prints each fitted value "
                       "with its 95%% interval (from the assumed uncertainty of each run), the "
                       "correlations and the sensitivities, and writes the fitted vehicle.")
    c.add_argument("--fit", help="comma-separated parameters (at most one per run), e.g. "
                   "no_load_speed_motor,stall_torque,lateral_friction")
    c.add_argument("--on", help="comma-separated runs: straight,curve,incline")
    c.add_argument("--vehicle", help="starting vehicle TOML (default: the Pioneer 3-AT preset)")
    c.add_argument("--model", default="slip", choices=sorted(MODELS))
    c.add_argument("--law", help="contact law of the slip model (default: the vehicle's)")
    c.add_argument("-o", "--output", help="vehicle TOML file to write")
    c.add_argument("--refit-preset", metavar="FILE",
                   help="re-fit the calibrated values of this vehicle file in place (the "
                   "preset: src/skidsteer/data/pioneer3at.toml), keeping its comments")
    c.set_defaults(func=cmd_calibrate)

    from .compare import add_cli as add_compare
    from .identify import add_cli as add_identify
    from .logs.cli import add_cli as add_logs
    from .report import add_cli as add_report
    from .sweep import add_cli as add_sweep

    add_identify(sub)
    add_compare(sub)
    add_report(sub)
    add_sweep(sub)
    add_logs(sub)
    return p


def main(argv: list[str] | None = None) -> int:
    """Run the command line; exit codes and the one-line errors: :mod:`skidsteer.errors`."""
    from .errors import run

    return run(build_parser, argv)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
