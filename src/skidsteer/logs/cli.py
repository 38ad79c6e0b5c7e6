"""``skidsteer logs fit|predict|crossval`` and the prediction figure.

``fit`` writes the vehicle TOML and, beside it, ``<name>.fit.json`` (parameters with 95 %
confidence intervals, the constant-ICR baseline's χ), which ``predict`` reads to score that
baseline.
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

import numpy as np

from ..vehicle import (
    FIGURE_SUFFIXES,
    ParameterError,
    atomic_output,
    atomic_write_text,
    check_output,
    dumps,
    load,
)
from . import DEFAULT_MAX_WINDOWS, DEFAULT_WINDOW, DIG_LENGTHS
from .fit import (
    crossval_terrains,
    fit_logs,
    predict,
    stderr_progress,
)
from .kinematic import Kinematic, KinematicFit
from .readers import read_log
from .score import PREDICTORS, format_table, format_targets, heading_errors, summarize


def _vehicle(path):
    from importlib import resources

    if path:
        return load(path)
    return load(resources.files("skidsteer").joinpath("data/husky_a200.toml"))


def _read(runs, args):
    return [read_log(r, args.format, args.map) for r in runs]


def sidecar(vehicle_path) -> Path:
    p = Path(vehicle_path)
    return p.with_name(p.stem + ".fit.json")


def cmd_fit(args) -> int:
    check_output(args.output, "-o")
    logs = _read(args.runs, args)
    start = _vehicle(args.vehicle)
    from ..progress import Steps

    with Steps("grid simulations") as steps:
        fit = fit_logs(start, logs, window=args.window, max_windows=args.max_windows,
                       progress=stderr_progress, digs=args.dig_lengths, steps=steps)
    print(fit.report())
    lines = [f"# fitted by `skidsteer logs fit` on {', '.join(fit.runs)}"]
    for k, e in fit.parameters.items():
        lo, hi = e.ci95
        ci = f", 95% CI [{lo:.4g}, {hi:.4g}]" if math.isfinite(e.stderr) else ""
        lines.append(f"# {k} = {e.value:.5g}: {e.how}{ci}")
    lines.append(f"# contact law {fit.law}: the smallest in-sample yaw-rate error of "
                 + ", ".join(f"{k} {v:.4f}" for k, v in fit.law_rmse.items()) + " rad/s")
    if fit.kinematic is not None and fit.kinematic.stack_weight is not None:
        lines.append(f"# stacked yaw rate = {fit.kinematic.stack_weight:.3f} model + "
                     f"{1 - fit.kinematic.stack_weight:.3f} {fit.kinematic.best} "
                     f"(weight by leave-one-run-out; in {sidecar(args.output).name})")
    lines.append("# yaw rate used: " + yaw_rate_used(fit.kinematic))
    text = "\n".join(lines) + "\n" + dumps(fit.vehicle)
    side = sidecar(args.output)
    with atomic_output(side) as tmp:
        Path(tmp).write_text(json.dumps(fit.to_dict(), indent=2) + "\n", encoding="utf-8")
        atomic_write_text(args.output, text)
    print(f"wrote {args.output} and {side}")
    return 0


def yaw_rate_used(kin: KinematicFit | None) -> str:
    """What the fitted vehicle's yaw rate is, for its file's comments: physics + residual
    where the residual was kept (its coefficients), else the physics alone and why."""
    r = None if kin is None else kin.residual
    if r is None:
        return "physics alone (no residual fitted)"
    if not r.kept:
        inner = ", ".join(f"{k} {v:.4f}" for k, v in r.inner_rmse.items())
        return ("physics alone: the residual did not lower the leave-one-run-out yaw-rate "
                "error" + (f" ({inner} rad/s)" if inner else " (fewer than three runs)"))
    c0, c1, c2 = r.coef
    return (f"physics + residual, ({c0:.4f} + {c1:.4f} κ + {c2:.4f} s/m · |v̄|) × physics, "
            f"κ and v̄ through a {r.lag_s:.3f} s lag (leave-one-run-out yaw-rate RMSE model "
            f"{r.inner_rmse['model']:.4f}, residual {r.inner_rmse['residual']:.4f} rad/s; "
            "`logs predict` scores both)")


def baselines_of(vehicle_path, chi: float | None) -> KinematicFit | None:
    """The kinematic baselines for ``logs predict``: those of the vehicle's ``.fit.json``
    (fitted on its runs by ``logs fit``), or, with ``--chi``, constant χ alone; None (ideal
    differential drive alone) when neither is there."""
    if chi is not None:
        return KinematicFit({"constant_icr": Kinematic("constant_icr", {"chi": chi})},
                            "constant_icr", {}, "given: --chi")
    side = sidecar(vehicle_path)
    kin = (json.loads(side.read_text(encoding="utf-8")).get("kinematic")
           if side.is_file() else None)
    if kin is None:
        print(f"note: no kinematic baselines in {side.name} beside the vehicle and no --chi: "
              "only ideal differential drive is scored beside the model")
        return None
    return KinematicFit.from_dict(kin)


def cmd_predict(args) -> int:
    check_output(args.output, "--output")
    check_output(args.plot, "--plot", FIGURE_SUFFIXES)
    check_output(args.csv, "--csv", (".csv",))
    check_output(args.mcap, "--mcap", (".mcap",))
    vehicle = load(args.vehicle)
    kin = baselines_of(args.vehicle, args.chi)
    logs = _read(args.runs, args)
    preds = []
    for log in logs:
        print(f"predicting {log.name} ...", flush=True)
        preds.append(predict(vehicle, log, kin, window=args.window))
    rows = [p.scores() for p in preds]
    for r in rows:
        y, h = r["yaw_rate_rmse"], r["heading_drift_5s_deg"]
        cur = f"; current {r['current_rmse']['model']:.3f} A" if "current_rmse" in r else ""
        print(f"{r['run']:24s} {r['ticks']} ticks, yaw-rate RMSE (rad/s) / 5 s heading drift "
              "(RMS, °): " + ", ".join(f"{k} {y[k]:.4f} / {h[k]:.1f}" for k in PREDICTORS
                                       if k in y) + cur)
    summary = summarize([p.series() for p in preds])
    if len(preds) > 1:
        y = summary["yaw_rate_rmse"]
        print(f"over {len(preds)} runs (95 % bootstrap intervals over runs, "
              f"{summary['bootstrap']['resamples']} resamples, seed "
              f"{summary['bootstrap']['seed']}): yaw-rate RMSE run mean / pooled: "
              + ", ".join(f"{k} {y['run_mean'][k]:.4f} / {y[k]:.4f}" for k in PREDICTORS
                          if k in y))
    if args.output:
        atomic_write_text(args.output, json.dumps(
            {"vehicle": vehicle.name, "kinematic": None if kin is None else kin.to_dict(),
             "runs": rows, "over_runs": summary}, indent=2) + "\n")
        print(f"wrote {args.output}")
    if args.csv:
        atomic_write_text(args.csv, predictions_csv(preds))
        print(f"wrote {args.csv}")
    if args.plot:
        plot_predictions(preds, args.plot)
        print(f"wrote {args.plot}")
    if args.mcap:
        from ..views.watch import write_log_mcap

        names = [k for k in PREDICTORS if all(k in p.predictions for p in preds)]
        counts = write_log_mcap(preds, names, vehicle, args.mcap)
        print(f"wrote {args.mcap} ({sum(counts.values())} messages on {len(counts)} "
              "channels; open it in Foxglove)")
    return 0


def predictions_csv(preds) -> str:
    """CSV text: one row per scored tick of every run, the logged signals beside every
    predictor's yaw rate and the headings integrated from the run's first tick (units in
    the column names; heading ``Σ ψ̇_k Δt_k``, :mod:`skidsteer.logs.score`)."""
    import csv
    import io

    names = [k for k in PREDICTORS if all(k in p.predictions for p in preds)]
    cols = (["run", "t_s", "wheel_left_m_per_s", "wheel_right_m_per_s", "gyro_wz_rad_per_s"]
            + [f"{k}_wz_rad_per_s" for k in names] + ["gyro_heading_rad"]
            + [f"{k}_heading_rad" for k in names]
            + ["current_left_A", "current_right_A", "model_current_left_A",
               "model_current_right_A"])
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(cols)
    for p in preds:
        head = p.series().headings()
        gyro = head["gyro"]
        m = len(p.t)
        nan = np.full((m, 2), np.nan)
        cur = p.current if p.current is not None else nan
        mcur = p.model_current if p.model_current is not None else nan
        for k in range(m):
            w.writerow([p.name] + [repr(float(x)) for x in (
                p.t[k], p.wheel_left[k], p.wheel_right[k], p.wz[k],
                *(p.predictions[n][k] for n in names), gyro[k], *(head[n][k] for n in names),
                cur[k, 0], cur[k, 1], mcur[k, 0], mcur[k, 1])])
    return buf.getvalue()


def crossval_dirs(vehicle, dirs, fmt=None, mapping=None, window=DEFAULT_WINDOW,
                  max_windows=DEFAULT_MAX_WINDOWS, progress=stderr_progress,
                  digs=DIG_LENGTHS):
    """Cross-validate each directory (one terrain's runs) and return the results; one tread
    lag for the robot, fitted in each fold on every training run of every directory
    (:func:`~skidsteer.logs.fit.crossval_terrains`)."""
    terrains = []
    for d in dirs:
        p = Path(d)
        if not p.is_dir():
            raise ParameterError(f"crossval: {str(p)!r} is not a directory")
        files = (sorted(p.glob("pro_*.csv")) if fmt in (None, "borealtc")
                 else sorted(p.glob("*.csv" if fmt == "csv" else "*")))
        if not files:
            raise ParameterError(f"crossval: no runs in {str(p)!r}")
        terrains.append([read_log(f, fmt, mapping) for f in files])
    from ..progress import Steps

    with Steps("grid simulations") as steps:
        return crossval_terrains(vehicle, terrains, window=window, max_windows=max_windows,
                                 progress=progress, digs=digs, steps=steps)


def format_parameters(terrains) -> str:
    """Markdown: per terrain (dicts of :meth:`~skidsteer.logs.fit.CrossValidation.to_dict`,
    or ``cv.json`` read back), the yaw-rate RMSE (rad/s) pooled over the held-out ticks, with
    ratios, and the fitted parameters' means over the folds (and the contact law chosen in
    the folds, where more than one was)."""
    spreads = [t["parameter_spread"] for t in terrains]
    show_law = len(set().union(*(sp["contact_law"] for sp in spreads))) > 1
    head = ("| terrain | runs (turning) | model | constant χ | differential drive | "
            "model / χ | model / diff. drive | current RMSE (A) | fitted µx, µy/µx, f_r, τ (s) |"
            + (" contact law (folds) |" if show_law else ""))
    lines = [head, "|" + "---|" * (10 if show_law else 9)]
    for t, sp in zip(terrains, spreads):
        p = t["pooled"]
        cur = f"{p['current_rmse']:.2f}" if "current_rmse" in p else "—"
        par = (f"{sp['friction_coefficient']['mean']:.3f}, {sp['lateral_ratio']['mean']:.3f} "
               f"± {sp['lateral_ratio']['std']:.3f}, {sp['rolling_resistance']['mean']:.3f}, "
               f"{sp['tread_lag']['mean']:.2f}")
        law = (" " + ", ".join(f"{k.replace('shear-displacement', 'shear')} ({n})"
                               for k, n in sp["contact_law"].items()) + " |") if show_law else ""
        lines.append(f"| {t['terrain']} | {len(t['folds'])} ({p['turning_runs']}) | "
                     f"{p['model']:.4f} | {p['constant_icr']:.4f} | "
                     f"{p['differential_drive']:.4f} | {p['ratio_to_constant_icr']:.2f} | "
                     f"{p['ratio_to_differential_drive']:.2f} | {cur} | {par} |" + law)
    return "\n".join(lines)


def cmd_crossval(args) -> int:
    check_output(args.output, "--output")
    results = crossval_dirs(_vehicle(args.vehicle), args.dirs, args.format, args.map,
                            args.window, args.max_windows, digs=args.dig_lengths)
    terrains = [cv.to_dict() for cv in results]
    print(format_targets(terrains))
    print()
    print(format_table(terrains))
    print()
    print(format_parameters(terrains))
    if args.output:
        atomic_write_text(args.output, json.dumps({"terrains": terrains}, indent=2) + "\n")
        print(f"wrote {args.output}")
    return 0


def plot_predictions(preds, path: str | os.PathLike | None = None):
    """Figure per run: yaw rate (gyro, model, ideal differential drive, the best kinematic
    baseline), the open-loop heading error at the end of every 5 s window
    (:func:`skidsteer.logs.score.heading_errors`, plotted at the window's end) and the
    currents against time; last row: predicted against measured yaw rate and current for
    every run. The model is in the slip model's fixed colour (:func:`skidsteer.views.plots.
    colour_of`, a thick line), measurements black dots, differential drive grey (dashed), the
    best kinematic baseline pink (dots), runs in the last row told apart by a viridis scale
    (no model colour); panels without data (a log without currents) are left out. Saved (and
    closed) if ``path`` is given; returns the figure."""
    import matplotlib.pyplot as plt

    from ..views import plots

    model_c, chi_c = plots.colour_of("slip"), "#e377c2"
    n = len(preds)
    fig, axes = plt.subplots(n + 1, 3, figsize=(18, 3.0 * (n + 1)), squeeze=False,
                             layout="constrained")
    for row, p in zip(axes, preds):
        best = getattr(p, "best_kinematic", None)
        kin = p.predictions.get("best_kinematic")
        label = f"best kinematic ({best})" if best else "best kinematic"
        ax = row[0]
        ax.plot(p.t, p.wz, ".", ms=2, color="k", label="gyro")
        # the model as a thick line, the baselines over it thinner: they often coincide
        ax.plot(p.t, p.model, "-", lw=2.2, color=model_c, label="model (slip)")
        ax.plot(p.t, p.predictions["differential_drive"], "--", lw=1.0, color="0.5",
                label="differential drive")
        if kin is not None:
            ax.plot(p.t, kin, ".", ms=2.5, color=chi_c, label=label)
        ax.set_ylabel("yaw rate (rad/s)")
        ax.set_title(f"{p.name}: yaw rate", fontsize=9)
        plots.legend_outside(ax, markerscale=4)
        ax = row[1]
        dts = p.series().intervals()
        styles = {"model": {"ls": "-", "lw": 2.0, "color": model_c, "label": "model"},
                  "differential_drive": {"ls": "--", "lw": 1.0, "color": "0.5",
                                         "label": "differential drive"},
                  "best_kinematic": {"ls": ":", "lw": 1.5, "color": chi_c, "label": label}}
        for key, style in styles.items():
            if key in p.predictions:
                h = np.degrees(heading_errors(dts, p.predictions[key] - p.wz))
                ax.plot(p.t[len(p.t) - len(h):], h, **style)
        ax.axhline(0.0, color="k", lw=0.5)
        ax.set_ylabel("heading error after 5 s (°)")
        ax.set_title(f"{p.name}: open-loop heading drift over 5 s windows", fontsize=9)
        plots.legend_outside(ax)
        ax = row[2]
        if p.current is None:
            fig.delaxes(ax)
            row = row[:2]
        else:
            for k, (side, ls, mc) in enumerate((("left", "-", "k"), ("right", "--", "0.5"))):
                ax.plot(p.t, p.current[:, k], ".", ms=2, color=mc, label=f"{side} logged")
                ax.plot(p.t, p.model_current[:, k], ls=ls, lw=0.9, color=model_c,
                        label=f"{side} model")
            ax.set_ylabel("|motor current| (A)")
            ax.set_title(f"{p.name}: currents", fontsize=9)
            plots.legend_outside(ax, markerscale=4)
        for a in row:
            a.set_xlabel("t (s)")
            a.grid(True, alpha=0.3)
    run_c = dict(zip((p.name for p in preds), plt.cm.viridis(np.linspace(0, 0.9, n))))
    fig.delaxes(axes[-1][2])
    ax = axes[-1][0]
    both = np.concatenate([np.concatenate([p.wz, p.model]) for p in preds])
    lo, hi = float(both.min()), float(both.max())
    pad = 0.05 * max(hi - lo, 1e-3)  # the data's own range (a spin one way fills the panel)
    for p in preds:
        ax.plot(p.wz, p.model, ".", ms=2, color=run_c[p.name], label=p.name)
    ax.plot([lo - pad, hi + pad], [lo - pad, hi + pad], "k-", lw=0.5,
            label="predicted = measured")
    ax.set_xlabel("measured yaw rate (rad/s)")
    ax.set_ylabel("predicted yaw rate (rad/s)")
    ax.set_aspect("equal")
    plots.legend_outside(ax, markerscale=4)
    ax.grid(True, alpha=0.3)
    ax = axes[-1][1]
    with_current = [p for p in preds if p.current is not None]
    if not with_current:
        fig.delaxes(ax)
    else:
        for p in with_current:
            ax.plot(p.current.ravel(), p.model_current.ravel(), ".", ms=2, color=run_c[p.name],
                    label=p.name)
        ax.plot(ax.get_xlim(), ax.get_xlim(), "k-", lw=0.5, label="predicted = logged")
        ax.set_xlabel("logged |current| (A)")
        ax.set_ylabel("predicted |current| (A)")
        plots.legend_outside(ax, markerscale=4)
        ax.grid(True, alpha=0.3)
    if path is not None:
        plots.save_figure(fig, path)
        plt.close(fig)
    return fig


__all__ = ["baselines_of", "crossval_dirs", "format_parameters", "plot_predictions",
           "predictions_csv", "yaw_rate_used"]
