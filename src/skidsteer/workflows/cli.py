"""The command-line arguments of the workflow commands (``identify``, ``export``, ``compare``,
``sweep``, ``logs``) and of ``report``: here, apart from the workflows themselves, so that ``skidsteer
COMMAND --help`` imports none of them (nor numpy); each command's body stays in its module and is
imported when the command runs (:func:`_handler`).
"""

from __future__ import annotations

import argparse
import importlib
import math


def _handler(module: str, name: str):
    """The command ``skidsteer.<module>.<name>(args)``, its module imported when it runs."""
    def run(args: argparse.Namespace) -> int:
        return getattr(importlib.import_module(f"skidsteer.{module}"), name)(args)
    run.__qualname__ = run.__name__ = name
    return run


def add_identify(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Register ``identify EXPERIMENTS -o VEHICLE.toml [--monte-carlo N] [--seed S]``."""
    p = subparsers.add_parser(
        "identify", help="identify vehicle parameters from lab experiments",
        description="Turn lab readings (an experiments TOML file) into a vehicle file, with a "
                    "table of identified parameters and their uncertainties.")
    p.add_argument("experiments", help="experiments TOML file (see docs/identify.md)")
    p.add_argument("-o", "--output", required=True, help="vehicle TOML file to write")
    p.add_argument("--monte-carlo", type=int, default=0, metavar="N",
                   help="also propagate uncertainties by Monte Carlo with N draws")
    p.add_argument("--seed", type=int, default=None, metavar="N",
                   help="seed of the Monte Carlo generator")
    p.set_defaults(func=_handler("workflows.identify", "run_cli"))
    return p


def add_compare(subparsers) -> None:
    """Register the ``export`` and ``compare`` sub-commands on an argparse sub-parser set."""
    from ..models import MODELS

    e = subparsers.add_parser("export", help="write the vehicle as MJCF (MuJoCo) or URDF")
    e.add_argument("--format", required=True, choices=("mjcf", "urdf"),
                   help="mjcf (MuJoCo) or urdf (Gazebo, ROS)")
    e.add_argument("--vehicle", help="vehicle TOML file or preset name (default pioneer3at)")
    e.add_argument("--slope-deg", type=float, default=0.0,
                   help="tilt the MJCF ground plane by this slope, degrees (uphill along x)")
    e.add_argument("--terrain", metavar="FILE", help="a TOML file with a [terrain] table: the "
                   "MJCF ground becomes its height field (docs/terrain.md)")
    e.add_argument("--extent", type=float, nargs=4, metavar=("X0", "X1", "Y0", "Y1"),
                   help="the height field's extent, m (default: a heightmap's own; required "
                   "for a step, ramp or bumps)")
    e.add_argument("-o", "--output", required=True, help="MJCF or URDF file to write")
    e.set_defaults(func=_handler("workflows.compare", "cmd_export"))

    c = subparsers.add_parser("compare", help="analytic model vs MuJoCo on one scenario "
                              "(with MuJoCo's sensitivity band), or --turns")
    c.add_argument("scenario", nargs="?", help="built-in scenario name or a scenario TOML file")
    c.add_argument("--model", choices=sorted(MODELS), default="coulomb",
                   help="analytic model; MuJoCo runs its drive law (default coulomb; a model "
                   "MuJoCo has no drive law for is refused, naming those it has)")
    c.add_argument("--turns", action="store_true",
                   help="steady turns over speed ratios: slip (friction circle) vs MuJoCo")
    c.add_argument("--no-band", action="store_true",
                   help="skip the sensitivity band (five extra MuJoCo runs)")
    c.add_argument("--vehicle", help="vehicle TOML file or preset name (default pioneer3at)")
    c.add_argument("--plot", dest="output", metavar="FILE",
                   help="comparison figure to write (PNG, PDF or SVG)")
    # -o/--output names a command's data file everywhere else (docs/getting-started.md)
    c.add_argument("-o", "--output", dest="output", help=argparse.SUPPRESS)
    c.set_defaults(func=_handler("workflows.compare", "cmd_compare"))


def add_sweep(subparsers) -> None:
    """Register ``sweep`` on the ``skidsteer`` command line."""
    s = subparsers.add_parser("sweep", help="Monte Carlo over parameter uncertainty (resumable)")
    s.add_argument("spec", help="sweep spec TOML (scenario, samples, [parameters.*])")
    s.add_argument("-o", "--output", required=True, help="results .csv or .parquet")
    s.add_argument("--chunk", type=int, default=1000, help="samples per chunk (default 1000)")
    s.add_argument("--scheduler", help="Dask scheduler address tcp://host:port (default: "
                   "in-process on all local cores)")
    s.add_argument("--seed", type=int, help="random seed (overrides the spec's)")
    s.add_argument("--plot", help="scatter plot of the end positions (PNG, PDF or SVG)")
    s.set_defaults(func=_handler("workflows.sweep", "cmd_sweep"))


def add_report(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Register ``report -o PATH [--vehicle F.toml] [--no-predict]``.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        The main parser's sub-command collection.

    Returns
    -------
    argparse.ArgumentParser
        The ``report`` parser, with ``func`` set to :func:`skidsteer.views.report.run_cli`.
    """
    p = subparsers.add_parser(
        "report", help="write the validation as one self-contained HTML page",
        description="Validation table, predictive table, path and velocity figures and the "
                    "parameters used, as one HTML file with the figures embedded.")
    p.add_argument("-o", "--output", required=True, help="HTML file to write")
    p.add_argument("--vehicle", help="vehicle TOML file or preset name (default pioneer3at)")
    p.add_argument("--no-predict", dest="predict", action="store_false",
                   help="skip the predictive mode (which takes a few minutes)")
    p.add_argument("--terrain-run", action="append", metavar="SCENARIO",
                   help="a scenario on ground other than one plane for the terrain section "
                   "(repeatable; run with body3d where installed, else MuJoCo)")
    p.set_defaults(func=_handler("views.report", "run_cli"))
    return p


def add_logs(subparsers) -> None:
    """Register ``skidsteer logs fit|predict|crossval`` (bodies: :mod:`skidsteer.logs.cli`)."""
    from ..logs import DEFAULT_MAX_WINDOWS, DEFAULT_WINDOW, DIG_LENGTHS, FORMATS, PRESET

    lp = subparsers.add_parser("logs", help="real robot drive logs: fit, predict, "
                               "cross-validate (BorealTC, CSV, ROS bags)")
    sub = lp.add_subparsers(dest="logs_command", required=True)

    def dig_option(p):
        p.add_argument("--dig-lengths", type=dig_lengths, default=DIG_LENGTHS,
                       metavar="L,L,...",
                       help="dig lengths (m) to choose among, 0 for no dig-in (default "
                       f"{','.join(f'{d:g}' for d in DIG_LENGTHS)}; '0': none, 6 times faster)")

    def common(p):
        p.add_argument("--format", choices=FORMATS,
                       help="log format (default: borealtc for pro_*.csv, csv for other "
                       ".csv, else bag)")
        p.add_argument("--map", help="column/topic map TOML for csv and bag logs")
        p.add_argument("--window", type=float, default=DEFAULT_WINDOW,
                       help=f"replay window, s (default {DEFAULT_WINDOW:g})")

    f = sub.add_parser("fit", help="fit a vehicle to runs of one terrain")
    f.add_argument("runs", nargs="+", help="runs (BorealTC: the pro_NN.csv files)")
    f.add_argument("-o", "--output", required=True, help="vehicle TOML to write")
    f.add_argument("--vehicle", help=f"starting vehicle (default: the {PRESET} preset)")
    f.add_argument("--max-windows", type=window_count, default=DEFAULT_MAX_WINDOWS,
                   help="fit on this many windows per run, spread over it (default: every "
                   "window, the last partial one included)")
    dig_option(f)
    common(f)
    f.set_defaults(func=_handler("logs.cli", "cmd_fit"))

    p = sub.add_parser("predict", help="replay runs with a fitted vehicle and score them")
    p.add_argument("vehicle", help="vehicle TOML (from logs fit)")
    p.add_argument("runs", nargs="+", help="runs to replay (BorealTC: the pro_NN.csv files)")
    p.add_argument("--chi", type=float, help="steering efficiency of the constant-ICR "
                   "baseline, the only one then (default: every baseline from the vehicle's "
                   ".fit.json)")
    p.add_argument("-o", "--output", help="the scores as JSON to write")
    p.add_argument("--json", dest="output", help=argparse.SUPPRESS)  # old spelling of -o
    p.add_argument("--plot", help="figure to write (PNG, PDF or SVG)")
    p.add_argument("--csv", help="the predicted time series of every predictor beside the "
                   "logged signals, to write (.csv; units in the header)")
    p.add_argument("--mcap", metavar="FILE", help="the replay as MCAP for Foxglove: a robot "
                   "per heading (the gyro's and each predictor's) parting as they drift, the "
                   "yaw rates, headings, wheel speeds and currents as plots (.mcap)")
    common(p)
    p.set_defaults(func=_handler("logs.cli", "cmd_predict"))

    c = sub.add_parser("crossval", help="leave-one-run-out per terrain directory")
    c.add_argument("dirs", nargs="+", help="one directory per terrain")
    c.add_argument("--vehicle", help=f"starting vehicle (default: the {PRESET} preset)")
    c.add_argument("--max-windows", type=window_count, default=DEFAULT_MAX_WINDOWS,
                   help="fit on this many windows per run, spread over it (default: every "
                   "window, the last partial one included)")
    c.add_argument("-o", "--output", help="the results as JSON to write")
    c.add_argument("--json", dest="output", help=argparse.SUPPRESS)  # old spelling of -o
    dig_option(c)
    common(c)
    c.set_defaults(func=_handler("logs.cli", "cmd_crossval"))


def window_count(text: str) -> int:
    """``--max-windows``: a whole number of at least 1."""
    try:
        n = int(text)
    except ValueError:
        n = 0
    if n < 1:
        raise argparse.ArgumentTypeError(f"{text!r}: a whole number of windows per run, at "
                                         "least 1")
    return n


def dig_lengths(text: str) -> tuple[float, ...]:
    """``--dig-lengths``: comma-separated non-negative metres."""
    try:
        out = tuple(float(x) for x in text.split(","))
    except ValueError:
        out = ()
    if not out or any(not (math.isfinite(d) and d >= 0) for d in out):
        raise argparse.ArgumentTypeError(f"{text!r}: comma-separated non-negative lengths in "
                                         "m, e.g. 0,0.5,1")
    return out
