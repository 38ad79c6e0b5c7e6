"""Scores of drive-log predictions that cannot flatter: every tick, every predictor on the same
ticks, run means and pooled figures with bootstrap intervals over runs, open-loop heading drift.

**Ticks.** A run's predictions are scored on its ticks ``1 .. n−1`` (tick 0 is the replay's
initial condition), the last, partial replay window included
(:func:`skidsteer.logs.replay.windows`). Every predictor of a run is scored on the same ticks.

**Yaw rate.** Per run, the RMSE (rad/s) of each predictor against the gyro. Over runs: the
*run mean* (each run weighs the same) and the *pooled* figure (RMSE over every tick of every
run: long runs weigh more).

**Heading drift over 5 s** (:data:`HEADING_WINDOW`). For every start tick ``i`` whose window
``(t_i, t_i + 5 s]`` lies inside the run, the heading error at the window's end is
``Σ_{k=i+1}^{i+n} (ψ̇̂_k − ψ̇_k) Δt_k`` (rad; the gyro's value at ``t_k`` is its mean over
``(t_{k−1}, t_k]``, so ``ψ̇_k Δt_k`` is the heading change over that interval, exactly), with
``n = round(5 s/Δt)`` ticks: the integrated predicted yaw rate against the integrated gyro,
open loop (nothing is reset inside the window; the replayed model does start each 6 s replay
window from the gyro's yaw rate at its first tick, :mod:`skidsteer.logs.replay`). Every start
tick is used, so the windows overlap and cover the tail of the run. A run shorter than the
window contributes one window, the whole run. The statistic is the RMS over windows of the
end-of-window error, in degrees (``heading_drift_5s_deg``), per run, run mean and pooled.

**Intervals.** Over runs: a percentile bootstrap that resamples whole runs with replacement,
:data:`BOOTSTRAP_RESAMPLES` resamples from ``numpy.random.default_rng(BOOTSTRAP_SEED)``
(deterministic), the same draws for every predictor, so that ratios (``model /
best_kinematic``) are paired. Within one run: a block bootstrap over consecutive blocks of
:data:`HEADING_WINDOW` (its ticks, or its heading windows), the same resamples and seed, so
that the autocorrelation of the errors within a block is kept (Künsch, "The jackknife and
the bootstrap for general stationary observations", Ann. Statist. 17(3), 1989).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..vehicle import ParameterError

HEADING_WINDOW = 5.0
"""s: the open-loop horizon of ``heading_drift_5s_deg``."""

BOOTSTRAP_RESAMPLES = 2000
"""Bootstrap resamples of every 95 % interval."""

BOOTSTRAP_SEED = 0
"""Seed of ``numpy.random.default_rng`` for every bootstrap (the intervals are reproducible)."""

PREDICTORS = ("model", "residual", "stacked", "differential_drive", "constant_icr", "chi_lag",
              "extended_dd", "chi_turn", "best_kinematic")
"""The yaw-rate predictors of every table and JSON, in this order."""

PHYSICS = ("model", "residual", "stacked")
"""The predictors built on the replayed physics: the slip model alone, physics + residual
(:class:`skidsteer.logs.kinematic.Residual`) and the stacked blend."""

RATIOS = tuple((a, b) for a in PHYSICS for b in ("best_kinematic", "differential_drive"))
"""Paired ratios reported with intervals: ``a / b``."""


@dataclass
class RunSeries:
    """One run's logged yaw rate and every predictor's on the same ticks (rad/s, (M,)),
    the tick times ``t`` (s, (M,)) and the interval ``dt`` (s) before the first of them."""

    name: str
    t: np.ndarray
    dt: float
    wz: np.ndarray
    predictions: dict[str, np.ndarray]

    def __post_init__(self):
        for k, v in self.predictions.items():
            if np.shape(v) != np.shape(self.wz):
                raise ParameterError(f"{self.name}: predictor {k!r} has {np.shape(v)} values "
                                     f"for {np.shape(self.wz)} scored ticks")

    def intervals(self) -> np.ndarray:
        """Δt_k (s) of every scored tick."""
        return np.diff(np.concatenate([[self.t[0] - self.dt], self.t]))

    def headings(self) -> dict[str, np.ndarray]:
        """Heading ``ψ_k = Σ_{j≤k} ψ̇_j Δt_j`` (rad, (M,)) from the run's first scored tick,
        of the gyro (``"gyro"``) and of every predictor: what the heading drift scores."""
        dts = self.intervals()
        return {k: np.cumsum(np.asarray(v, float) * dts)
                for k, v in {"gyro": self.wz, **self.predictions}.items()}


def heading_errors(t_intervals: np.ndarray, err: np.ndarray,
                   window: float = HEADING_WINDOW) -> np.ndarray:
    """End-of-window heading errors (rad) of every window of ``window`` s (module docstring):
    ``err`` the yaw-rate error on each tick (rad/s), ``t_intervals`` its Δt_k (s)."""
    dts = np.asarray(t_intervals, float)
    e = np.concatenate([[0.0], np.cumsum(np.asarray(err, float) * dts)])
    n = max(1, round(window / float(np.median(dts))))
    if len(err) <= n:
        return e[-1:] - e[:1]
    return e[n:] - e[:-n]


def _blocks(values: np.ndarray, block: int) -> tuple[np.ndarray, np.ndarray]:
    """Sums of squares and counts of consecutive blocks of ``block`` values (the last
    block may be shorter)."""
    v = np.asarray(values, float)
    edges = np.arange(0, len(v), block)
    return np.add.reduceat(v * v, edges), np.diff(np.append(edges, len(v)))


def _draws(n: int) -> np.ndarray:
    rng = np.random.default_rng(BOOTSTRAP_SEED)
    return rng.integers(0, n, size=(BOOTSTRAP_RESAMPLES, n))


def _ci(samples: np.ndarray) -> list[float]:
    lo, hi = np.nanpercentile(samples, [2.5, 97.5])
    return [float(lo), float(hi)]


def block_rms_ci(values: np.ndarray, block: int) -> list[float]:
    """95 % block-bootstrap interval of the RMS of ``values`` (module docstring)."""
    ss, cnt = _blocks(values, max(1, block))
    idx = _draws(len(ss))
    return _ci(np.sqrt(ss[idx].sum(axis=1) / cnt[idx].sum(axis=1)))


@dataclass
class _Stat:
    """Per run and predictor: sum of squares and count of the scored values."""

    ss: np.ndarray   # (R, P)
    n: np.ndarray    # (R, P)
    names: list[str]

    def per_run(self) -> np.ndarray:
        return np.sqrt(self.ss / self.n)


def _summary(stat: _Stat) -> dict:
    """Run mean and pooled RMS of each predictor with bootstrap intervals over runs, and the
    paired :data:`RATIOS`."""
    idx = _draws(stat.ss.shape[0])
    per_run = stat.per_run()
    mean_b = per_run[idx].mean(axis=1)                                 # (B, P)
    pooled_b = np.sqrt(stat.ss[idx].sum(axis=1) / stat.n[idx].sum(axis=1))
    mean = per_run.mean(axis=0)
    pooled = np.sqrt(stat.ss.sum(axis=0) / stat.n.sum(axis=0))
    out = {}
    for key, val, boot in (("run_mean", mean, mean_b), ("pooled", pooled, pooled_b)):
        d = {k: float(val[j]) for j, k in enumerate(stat.names)}
        d["ci95"] = {k: _ci(boot[:, j]) for j, k in enumerate(stat.names)}
        ratios = {}
        for a, b in RATIOS:
            if a in stat.names and b in stat.names:
                ja, jb = stat.names.index(a), stat.names.index(b)
                ratios[f"{a}/{b}"] = {"value": float(val[ja] / val[jb]),
                                      "ci95": _ci(boot[:, ja] / boot[:, jb])}
        d["ratios"] = ratios
        out[key] = d
    return out


def score_run(r: RunSeries) -> dict:
    """One run's scores: ``yaw_rate_rmse`` and ``heading_drift_5s_deg`` per predictor, each
    with ``ci95`` (block bootstrap within the run), the ticks and heading windows scored."""
    dts = r.intervals()
    block = max(1, round(HEADING_WINDOW / float(np.median(dts))))
    yaw, head = {}, {}
    yaw_ci, head_ci = {}, {}
    nwin = 0
    for k, p in r.predictions.items():
        err = p - r.wz
        yaw[k] = float(np.sqrt(np.mean(err * err)))
        yaw_ci[k] = block_rms_ci(err, block)
        h = np.degrees(heading_errors(dts, err))
        nwin = len(h)
        head[k] = float(np.sqrt(np.mean(h * h)))
        head_ci[k] = block_rms_ci(h, block)
    return {"ticks": len(r.wz), "heading_windows": nwin,
            "yaw_rate_rmse": {**yaw, "ci95": yaw_ci},
            "heading_drift_5s_deg": {**head, "ci95": head_ci}}


def summarize(runs: list[RunSeries], names: tuple[str, ...] | None = None) -> dict:
    """Scores over ``runs`` (one terrain): for ``yaw_rate_rmse`` and ``heading_drift_5s_deg``
    the pooled figure per predictor with ``ci95`` (these keys at the top, as for a run) and
    ``run_mean`` beside it, each with its paired ``ratios``; ``bootstrap`` says how the
    intervals were drawn."""
    if not runs:
        raise ParameterError("scoring needs at least one run")
    names = [k for k in (names or PREDICTORS) if all(k in r.predictions for r in runs)]
    ys, yn, hs, hn = [], [], [], []
    for r in runs:
        dts = r.intervals()
        ys.append([float(np.sum((r.predictions[k] - r.wz) ** 2)) for k in names])
        yn.append([len(r.wz)] * len(names))
        hh = [np.degrees(heading_errors(dts, r.predictions[k] - r.wz)) for k in names]
        hs.append([float(h @ h) for h in hh])
        hn.append([len(h) for h in hh])
    out = {"runs": len(runs), "ticks": int(sum(len(r.wz) for r in runs)),
           "bootstrap": {"over": "runs, with replacement", "resamples": BOOTSTRAP_RESAMPLES,
                         "seed": BOOTSTRAP_SEED, "interval": "percentile, 95 %"}}
    for key, ss, n in (("yaw_rate_rmse", ys, yn), ("heading_drift_5s_deg", hs, hn)):
        s = _summary(_Stat(np.array(ss, float), np.array(n, float), names))
        out[key] = {**s["pooled"], "run_mean": s["run_mean"]}
    return out


def series_rmse(runs: list[tuple[np.ndarray, dict[str, np.ndarray]]]) -> dict:
    """Run mean and pooled RMSE with bootstrap intervals over runs of any per-run series:
    ``runs`` a list of ``(truth, {name: prediction})`` with arrays of one shape per run (for
    the current-driven replay's wheel speeds, :func:`current_hook`)."""
    names = list(runs[0][1])
    ss = [[float(np.sum((np.asarray(p[k], float) - truth) ** 2)) for k in names]
          for truth, p in runs]
    n = [[np.size(truth)] * len(names) for truth, _ in runs]
    s = _summary(_Stat(np.array(ss, float), np.array(n, float), names))
    return {**s["pooled"], "run_mean": s["run_mean"]}


def current_hook():
    """The current-driven replay module :mod:`skidsteer.logs.current` where it exists, else
    None. Its contract, called by :func:`skidsteer.logs.fit.crossval_terrains` in every fold:
    ``current.crossval_fold(vehicle, train_logs, log) -> {"t": (M,), "wheel_speed": {"logged":
    (M, 2), "model": (M, 2), "arx": (M, 2), ...}, "yaw_rate": {"logged": (M,), "model": (M,),
    "arx": (M,), ...}}`` (m/s, rad/s; every predictor beside ``logged`` is scored;
    ``vehicle`` the fold's fitted vehicle, ``train_logs`` its training runs); the scores go
    under ``current_driven``."""
    import importlib

    try:
        return importlib.import_module(f"{__package__}.current")
    except ModuleNotFoundError as e:
        if e.name != f"{__package__}.current":
            raise
        return None


def current_driven_scores(series: list[dict]) -> dict:
    """``current_driven``: ``wheel_speed_rmse`` and ``yaw_rate_rmse`` of ``model``, ``arx``
    and every other predictor of the series over the runs of :func:`current_hook`'s
    outputs (one per held-out run)."""
    out = {}
    for key, sig in (("wheel_speed_rmse", "wheel_speed"), ("yaw_rate_rmse", "yaw_rate")):
        out[key] = series_rmse([(np.asarray(s[sig]["logged"], float),
                                 {k: v for k, v in s[sig].items() if k != "logged"})
                                for s in series])
    return out


def _fmt(v: float, ci: list[float], digits: int = 2) -> str:
    return f"{v:.{digits}f} [{ci[0]:.{digits}f}, {ci[1]:.{digits}f}]"


def table_header(whos: tuple[str, ...]) -> str:
    """The header of :func:`format_table` for the physics predictors ``whos`` (of
    :data:`PHYSICS`, those every terrain has)."""
    label = {"model": "model", "residual": "physics + residual", "stacked": "stacked"}
    cells = ["terrain", "runs", "ticks"]
    for base in ("best kinematic", "ideal DD"):
        for who in whos:
            cells += [f"{label[who]} / {base}, run mean", "pooled"]
    cells.append("best kinematic (folds)")
    if "residual" in whos:
        cells.append("residual kept (folds)")
    if "stacked" in whos:
        cells.append("stack weight w, mean [min, max]")
    cells += [f"heading drift 5 s (°), {label[whos[0]]}", *(label[w] for w in whos[1:]),
              "best kinematic", "ideal DD"]
    return "| " + " | ".join(cells) + " |"


def format_table(terrains: list[dict]) -> str:
    """Markdown: per terrain (dicts of :meth:`skidsteer.logs.fit.CrossValidation.to_dict`,
    or the same read back from ``cv.json``), the paired ratios with their 95 % bootstrap
    intervals over runs, the baseline the folds chose, the stacked predictor's weight over
    the folds (where there is one), and the RMS 5 s heading drift (pooled over windows, with
    intervals)."""
    whos = tuple(k for k in PHYSICS if all(k in t["yaw_rate_rmse"] for t in terrains))
    header = table_header(whos)
    lines = [header, "|" + "---|" * (header.count("|") - 1)]
    for t in terrains:
        y, h = t["yaw_rate_rmse"], t["heading_drift_5s_deg"]

        def ratio(who, base, m, y=y):
            r = (y[m] if m == "run_mean" else y)["ratios"][f"{who}/{base}"]
            return _fmt(r["value"], r["ci95"])

        chosen = ", ".join(f"{k} {v}" for k, v in t["best_kinematic_choice"].items())
        cells = [t["terrain"], str(t["runs"]), str(t["ticks"])]
        for base in ("best_kinematic", "differential_drive"):
            cells += [ratio(who, base, m) for who in whos for m in ("run_mean", "pooled")]
        cells.append(chosen)
        if "residual" in whos:
            kept = [bool((f["kinematic"].get("residual") or {}).get("kept")) for f in t["folds"]]
            cells.append(f"{sum(kept)} of {len(kept)}")
        if "stacked" in whos:
            w = [f["kinematic"]["stack_weight"] for f in t["folds"]]
            cells.append(f"{np.mean(w):.2f} [{min(w):.2f}, {max(w):.2f}]")
        cells += [_fmt(h[k], h["ci95"][k], 1) for k in (*whos, "best_kinematic",
                                                         "differential_drive")]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def format_targets(terrains: list[dict]) -> str:
    """Markdown: per terrain, issue 22's four targets for the physics ``model`` against the
    numbers they are judged on (the dicts of :func:`format_table`), and whether each is met:

    * yaw rate below ``best_kinematic``: the paired ratio under 1, run mean and pooled;
    * at or below half of ideal differential drive: the ratio at most 0.5, run mean and pooled;
    * the RMS 5 s heading drift (pooled over windows) below ``best_kinematic``'s;
    * the current-driven replay below ARX: the model's RMSE over the lower of the two ARX
      forms' (``arx``, ``arx_start``), wheel speed and yaw rate, run mean and pooled, all
      under 1 (shown: the largest of the four ratios).

    A target is met on the point values, as the issue states it; the intervals are in
    :func:`format_table`."""
    header = ("| terrain | model / best kinematic, run mean | pooled | model / ideal DD, run mean "
              "| pooled | heading drift 5 s (°), model | best kinematic | current-driven / ARX, "
              "worst of four | targets met |")
    lines = [header, "|" + "---|" * 9]
    for t in terrains:
        y, h, c = t["yaw_rate_rmse"], t["heading_drift_5s_deg"], t["current_driven"]

        def r(name, m, y=y):
            return (y["run_mean"] if m == "run_mean" else y)["ratios"][name]["value"]

        kin = [r("model/best_kinematic", m) for m in ("run_mean", "pooled")]
        dd = [r("model/differential_drive", m) for m in ("run_mean", "pooled")]
        cur = max(s["model"] / min(s["arx"], s["arx_start"])
                  for f in ("wheel_speed_rmse", "yaw_rate_rmse")
                  for s in (c[f], c[f]["run_mean"]))
        met = {"below best kinematic": max(kin) < 1, "≤ ½ ideal DD": max(dd) <= 0.5,
               "5 s drift": h["model"] < h["best_kinematic"], "current-driven": cur < 1}
        said = ", ".join(k for k, v in met.items() if v) or "none"
        lines.append(f"| {t['terrain']} | {kin[0]:.2f} | {kin[1]:.2f} | {dd[0]:.2f} | "
                     f"{dd[1]:.2f} | {h['model']:.1f} | {h['best_kinematic']:.1f} | {cur:.2f} "
                     f"| {sum(met.values())} of 4: {said} |")
    return "\n".join(lines)


__all__ = ["BOOTSTRAP_RESAMPLES", "BOOTSTRAP_SEED", "HEADING_WINDOW", "PHYSICS", "PREDICTORS",
           "RATIOS", "RunSeries", "block_rms_ci", "current_driven_scores",
           "current_hook", "format_table", "format_targets", "heading_errors", "score_run",
           "series_rmse", "summarize", "table_header"]
