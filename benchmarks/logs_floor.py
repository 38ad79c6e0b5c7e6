"""The measurement floor of the drive-log yaw-rate scores (docs/logs.md section 4): how much
of the yaw-rate RMSE no predictor driven by the logged wheel speeds can remove.

The scored target (:mod:`skidsteer.logs.score`) is the gyro's mean over each log interval
``(t_{k-1}, t_k]`` (:func:`skidsteer.logs.drivelog.resample`: about 15 samples of the 100 Hz
gyro in a 0.154 s BorealTC tick), on the ticks ``1 .. n−1`` of every run. Per run, on those
ticks, this script measures (rad/s):

* ``white``: the gyro's sample-to-sample noise in that tick mean. The white-noise variance of
  the 100 Hz samples is ``σ² = mean((Δ²w)²)/6`` (the second difference of a white sequence
  has variance 6σ², and a signal smooth over 0.01 s adds almost nothing to it), and a mean
  over ``m_k`` samples keeps ``σ²/m_k``: the figure is ``σ (mean 1/m_k)^½``. It holds sensor
  noise and vibration faster than a few samples alike.
* ``above_nyquist``: the part of the target above the wheel-speed ticks' Nyquist frequency
  ``f_N = 1/(2 Δt)`` (3.25 Hz): the tick mean of ``w − lowpass(w)``, ``lowpass`` a zero-phase
  4th-order Butterworth at ``f_N`` (``scipy.signal.sosfiltfilt``; an analysis split, not a
  predictor). The wheel speeds, sampled at ``1/Δt``, carry nothing of what the robot does
  faster than ``f_N`` except what aliases into them; the yaw response to the wheels is low-pass
  (the body's inertia, the tread lag), so this part is vibration and noise, not steering. It
  is an estimate of unpredictable content, not a bound: a nonlinear model could in principle
  put some of it there.
* ``oracle_run``: the RMSE of the best *linear* causal predictor of the run from both wheel
  speeds, fitted on the scored ticks of the run itself: least squares of ``ψ̇_k`` on a constant
  and ``v_L``, ``v_R`` at ticks ``k, k−1, …, k−J`` (``J + 1`` taps each, ``J = ⌊span/Δt⌋``,
  :data:`ORACLE_SPAN` s of past by default; ticks before the first are the first tick's
  speeds). In-sample and per run, it is a lower bound on the error of every predictor of that
  form with fixed coefficients on that run (the ideal and extended differential drives,
  constant χ and, to the FIR's length, ``chi_lag``). In-sample fits are optimistic (``2 J + 3``
  coefficients, ``5 J + 6`` with the turn terms; on a 62-tick run that is a large share):
  that makes the bound looser, never wrong.
* ``oracle_terrain``: the same FIR, one for all the terrain's runs, fitted on all of them
  (held-out runs included): a lower bound for any one linear wheel-speed FIR per terrain, which
  is what a predictor fitted per terrain and applied to a new run is.
* ``oracle_run_turn``, ``oracle_terrain_turn``: the same with three more signals through the
  same taps, ``x κ``, ``x |v̄|`` and ``x |x|`` (``x = (v_R − v_L)/t``, ``v̄`` the mean rim speed,
  κ ``chi_turn``'s turn ratio of the unlagged speeds, :mod:`skidsteer.logs.kinematic`): the
  ICR moving with the turn ratio and the speed, as ``chi_turn`` and the residual use them. A bound on that wider,
  still linear-in-coefficients class; the dig-in is outside it.

Per terrain, the run mean and the pooled figure (RMSE over every tick of every run) of each,
beside ideal differential drive (computed here; it must match the cross-validation's) and the
cross-validation's ``model`` and ``best_kinematic`` (read from ``--cv``, default
``docs/data/logs-crossval.json``), and the ratios to ideal differential drive. The physics
model is nonlinear (the dig-in), so on SNOW it can go below the linear oracle.

``--delays 0,0.1,0.2``: is there a transport lag between the encoders and the gyro? Every
run's wheel speeds delayed by each ``d`` s (``v(t_k − d)``, linear between ticks: causal),
the kinematic baselines ``constant_icr``, ``chi_lag`` and ``chi_turn`` fitted leave one run
out on the delayed runs, and their held-out yaw-rate RMSE (run mean / pooled) printed: a
pure delay that the first-order lags lack would lower ``chi_lag``'s and ``chi_turn``'s.

Usage (about 10 s of CPU; 50 s more with ``--delays``)::

    PYTHONPATH=src python benchmarks/logs_floor.py /path/to/borealtc [--delays 0,0.1,0.2]
"""

from __future__ import annotations

import argparse
import glob
import json
import math
import os
from dataclasses import replace
from importlib import resources

import numpy as np
from scipy import signal

import skidsteer as ss
from skidsteer.logs import drivelog, readers
from skidsteer.logs.kinematic import fit_one, side_difference

ORACLE_SPAN = 3.0
"""s: the past of the wheel speeds the oracle FIR sees (``chi_lag``'s fitted lags are 1 s
and less on these runs; three of them cover 95 % of a first-order step)."""

TERRAINS = ("ASPHALT", "FLOORING", "ICE", "SANDY_LOAM", "SNOW")
ORACLES = ("oracle_run", "oracle_run_turn", "oracle_terrain", "oracle_terrain_turn")
PARTS = ("differential_drive", "white", "above_nyquist", *ORACLES)


def read_gyro(pro: str) -> tuple[np.ndarray, np.ndarray]:
    """The raw 100 Hz gyro ``(t, wz)`` (s, rad/s) of a BorealTC run."""
    _, imu = readers.borealtc_pair(pro)
    header, table = readers.read_table(imu)
    return (readers.column(imu, header, table, "time")[0],
            readers.column(imu, header, table, "wz")[0])


def taps_for(logs: list[drivelog.DriveLog], span: float = ORACLE_SPAN) -> int:
    """``J + 1``: the FIR's taps for ``span`` s of past at the logs' median tick."""
    return math.floor(span / float(np.median([lg.dt for lg in logs])) + 1e-6) + 1


def fir_design(log: drivelog.DriveLog, taps: int, track: float,
               turn: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """The oracle's regressors on the scored ticks ``1 .. n−1`` (a constant, then ``taps``
    past values of each signal, module docstring) and the gyro there (rad/s)."""
    vl, vr = np.asarray(log.wheel_left, float), np.asarray(log.wheel_right, float)
    sig = [vl, vr]
    if turn:
        x, vbar = (vr - vl) / track, 0.5 * (vr + vl)
        half = np.abs(x) * track / 2
        kappa = np.divide(half, np.abs(vbar) + half, out=np.zeros_like(x),
                          where=(np.abs(vbar) + half) > 0)
        sig += [x * kappa, x * np.abs(vbar), x * np.abs(x)]
    n = len(log)
    cols = [np.ones(n)]
    for v in sig:
        padded = np.concatenate([np.full(taps - 1, v[0]), v])
        cols += [padded[taps - 1 - j: taps - 1 - j + n] for j in range(taps)]
    return np.column_stack(cols)[1:], np.asarray(log.wz, float)[1:]


def _lstsq_ss(a: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Squared residuals of the least-squares fit of ``y`` on ``a``."""
    coef, *_ = np.linalg.lstsq(a, y, rcond=None)
    r = a @ coef - y
    return r * r


def floor_parts(log: drivelog.DriveLog, t_imu: np.ndarray, w_imu: np.ndarray,
                track: float, taps: int) -> dict[str, float]:
    """Per run: sums of squares over the scored ticks of ideal differential drive, ``white``,
    ``above_nyquist`` and the per-run oracles (module docstring), ``ticks`` their number;
    ``log.wz`` must be ``w_imu``'s tick mean on ``log.t``."""
    t_imu, w_imu = np.asarray(t_imu, float), np.asarray(w_imu, float)
    tick = log.t
    d2 = np.diff(w_imu, 2)
    sigma2 = float(np.mean(d2 * d2)) / 6.0
    counts = np.diff(np.searchsorted(t_imu, tick, side="right")).astype(float)
    fs = 1.0 / float(np.median(np.diff(t_imu)))
    sos = signal.butter(4, 0.5 / log.dt, fs=fs, output="sos")
    high = drivelog.resample(t_imu, w_imu - signal.sosfiltfilt(sos, w_imu), tick)[1:]
    dd = side_difference(log, track)[1:] - np.asarray(log.wz, float)[1:]
    return {"ticks": len(tick) - 1, "differential_drive": float(dd @ dd),
            "white": sigma2 * float(np.sum(1.0 / np.maximum(counts, 1.0))),
            "above_nyquist": float(high @ high),
            "oracle_run": float(np.sum(_lstsq_ss(*fir_design(log, taps, track)))),
            "oracle_run_turn": float(np.sum(_lstsq_ss(*fir_design(log, taps, track, True))))}


def terrain_oracles(logs: list[drivelog.DriveLog], track: float, taps: int) -> list[dict]:
    """Per run, the sums of squares of the one-FIR-per-terrain oracles (module docstring)."""
    out = [{} for _ in logs]
    for key, turn in (("oracle_terrain", False), ("oracle_terrain_turn", True)):
        parts = [fir_design(lg, taps, track, turn) for lg in logs]
        sq = _lstsq_ss(np.vstack([a for a, _ in parts]), np.concatenate([y for _, y in parts]))
        edges = np.cumsum([0] + [len(y) for _, y in parts])
        for i in range(len(logs)):
            out[i][key] = float(np.sum(sq[edges[i]:edges[i + 1]]))
    return out


def summarise(runs: list[dict], names) -> dict[str, dict[str, float]]:
    """Run mean and pooled RMS of every sum of squares ``names`` over ``runs`` (dicts with
    ``ticks``)."""
    n = np.array([r["ticks"] for r in runs], float)
    out = {}
    for k in names:
        ss_ = np.array([r[k] for r in runs], float)
        out[k] = {"run_mean": float(np.mean(np.sqrt(ss_ / n))),
                  "pooled": float(np.sqrt(ss_.sum() / n.sum()))}
    return out


def terrain_floor(root: str, terrain: str, track: float, cv: dict,
                  span: float = ORACLE_SPAN) -> dict[str, dict[str, float]]:
    """:func:`summarise` of every part, ``model`` and ``best_kinematic`` (from the
    cross-validation's per-run RMSEs ``cv``) over one terrain's runs."""
    pros = sorted(glob.glob(os.path.join(root, terrain, "pro_*.csv")))
    logs = [readers.read_borealtc(p) for p in pros]
    taps = taps_for(logs, span)
    runs = [floor_parts(lg, *read_gyro(p), track, taps) | o
            for p, lg, o in zip(pros, logs, terrain_oracles(logs, track, taps), strict=True)]
    for lg, r in zip(logs, runs, strict=True):
        s = cv[lg.name]
        dd = math.sqrt(r["differential_drive"] / r["ticks"])
        if not math.isclose(dd, s["differential_drive"], rel_tol=1e-6):
            raise SystemExit(f"{lg.name}: ideal DD {dd:.6g} rad/s is not the cross-"
                             f"validation's {s['differential_drive']:.6g}: another track or "
                             "other ticks")
        for k in ("model", "best_kinematic"):
            r[k] = s[k] ** 2 * r["ticks"]
    return summarise(runs, ("model", "best_kinematic", *PARTS))


RATIO_COLUMNS = {
    "white": "gyro white noise in the tick mean",
    "above_nyquist": "gyro above the ticks' Nyquist",
    "oracle_run": "linear FIR, each run fitted on itself",
    "oracle_run_turn": "+ turn terms",
    "oracle_terrain": "one linear FIR per terrain, fitted on all its runs",
    "oracle_terrain_turn": "+ turn terms",
    "best_kinematic": "best kinematic (held out)",
    "model": "model (held out)",
}
"""The columns of :func:`format_ratios` and their headers."""


def format_ratios(res: dict[str, dict]) -> str:
    """Markdown: per terrain (``res`` of :func:`terrain_floor`), every part over ideal
    differential drive's RMSE, run mean / pooled."""
    lines = ["| terrain | " + " | ".join(RATIO_COLUMNS.values()) + " |",
             "|---" * (len(RATIO_COLUMNS) + 1) + "|"]
    for t, sm in res.items():
        dd = sm["differential_drive"]
        lines.append(f"| {t} | " + " | ".join(
            " / ".join(f"{sm[c][m] / dd[m]:.2f}" for m in ("run_mean", "pooled"))
            for c in RATIO_COLUMNS) + " |")
    return "\n".join(lines)


def delayed(log: drivelog.DriveLog, delay: float) -> drivelog.DriveLog:
    """``log`` with its wheel speeds delayed by ``delay`` s: ``v(t_k − delay)``, linear
    between ticks (the first tick's speed before it)."""
    def f(v):
        return np.interp(log.t - delay, log.t, v)
    return replace(log, wheel_left=f(log.wheel_left), wheel_right=f(log.wheel_right))


def delay_check(root: str, track: float, delays) -> None:
    """Print the kinematic baselines' leave-one-run-out yaw-rate RMSE per delay (module
    docstring)."""
    names = ("constant_icr", "chi_lag", "chi_turn")
    print("\nheld-out yaw-rate RMSE (rad/s, run mean / pooled) with the wheel speeds delayed")
    print(f"{'terrain':11s}{'delay (s)':>10s}" + "".join(f"{n:>16s}" for n in names))
    for terrain in TERRAINS:
        logs = [readers.read_borealtc(p)
                for p in sorted(glob.glob(os.path.join(root, terrain, "pro_*.csv")))]
        for d in delays:
            runs = [delayed(lg, d) for lg in logs]
            cells = []
            for name in names:
                err = [fit_one(name, runs[:i] + runs[i + 1:], track).predict(lg, track)
                       - lg.wz[1:] for i, lg in enumerate(runs)]
                cells.append(f"{np.mean([np.sqrt(np.mean(e * e)) for e in err]):.4f}/"
                             f"{np.sqrt(np.mean(np.concatenate(err) ** 2)):.4f}")
            print(f"{terrain:11s}{d:10.2f}" + "".join(c.rjust(16) for c in cells))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("root", help="the BorealTC folder (ASPHALT/, FLOORING/, ... of pro_NN.csv "
                    "+ imu_NN.csv)")
    ap.add_argument("--cv", default=os.path.join(os.path.dirname(__file__), "..", "docs",
                                                  "data", "logs-crossval.json"),
                    help="the cross-validation JSON whose model and best_kinematic are shown")
    ap.add_argument("--span", type=float, default=ORACLE_SPAN,
                    help=f"s of past the oracle FIR sees (default {ORACLE_SPAN:g})")
    ap.add_argument("--delays", default="",
                    help="comma-separated delays (s) of the wheel speeds to check the kinematic "
                    "baselines at, leave one run out (default: none)")
    args = ap.parse_args(argv)
    track = ss.load(resources.files("skidsteer").joinpath("data/husky_a200.toml")).geometry.track
    with open(args.cv) as f:
        cv = {fold["run"]: fold["yaw_rate_rmse"] for t in json.load(f)["terrains"]
              for fold in t["folds"]}
    cols = ("model", "best_kinematic", *PARTS)
    short = {"model": "model", "best_kinematic": "best kin.", "differential_drive": "ideal DD",
             "white": "white", "above_nyquist": ">Nyquist", "oracle_run": "or. run",
             "oracle_run_turn": "or. run+turn", "oracle_terrain": "or. terrain",
             "oracle_terrain_turn": "or. terr.+turn"}
    res = {t: terrain_floor(args.root, t, track, cv, args.span) for t in TERRAINS}
    print(f"yaw-rate RMSE (rad/s), run mean / pooled; oracle FIR over {args.span:g} s of past; "
          "then the same over ideal differential drive (the target is 0.5)")
    print(f"{'terrain':11s}" + "".join(f"{short[c]:>16s}" for c in cols))
    for t, sm in res.items():
        print(f"{t:11s}" + "".join(f"{sm[c]['run_mean']:.4f}/{sm[c]['pooled']:.4f}".rjust(16)
                                   for c in cols))
    print("\n" + format_ratios(res))
    if args.delays:
        delay_check(args.root, track, [float(d) for d in args.delays.split(",")])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
