"""Side-by-side speed and accuracy of every path: scipy, compiled, batch, MuJoCo (issue 10).

One command measures everything and writes JSON plus the Markdown tables of
docs/performance.md::

    PYTHONPATH=src python benchmarks/bench_perf.py perf.json --md perf.md

Parts (``--parts``, default all):

``single``
    The ``curve`` and ``straight`` runs (5 s) of ``coulomb`` and ``slip``, best of
    ``--repeat`` wall times: scipy with the model's default method, scipy with each of RK45,
    LSODA, Radau, BDF, DOP853 at the model's tolerances (rtol 1e-6, atol 1e-9) and the fastest
    of them that is within 1 mm of the tight reference ("best scipy"), the compiled backend
    (RK45 and ROS at the same tolerances), MuJoCo at its defaults stepped in C
    (:func:`skidsteer.backends.mujoco.rollout_baseline`, the rollout call alone) and MuJoCo as
    the backend is used (``simulate(..., backend="mujoco")``). Accuracy: end-position distance
    from the tight reference, the compiled RK45 (scipy's RK45 step for step) at rtol 1e-9,
    atol 1e-12, itself checked against scipy Radau at the same tolerances. MuJoCo is another
    model of the robot (rigid contacts, its own friction): its distance is a model
    difference, not an integration error.
``accuracy``
    ``--random`` random torque pairs (±10 N·m a side) and as many random rim-speed pairs
    (±1 m/s, each run prescribed and PI-tracked), each on the flat and on a random plane
    (slope 0–15°, uphill azimuth 0–360°), 5 s: the end-position error of every fast setting
    (compiled RK45 and ROS single runs of both models; the batch at the 10,000-run settings)
    against the tight reference of the same model and inputs.
``batch``
    ``--batch`` five-second ``slip`` runs with random inputs (a third each torque, PI speed,
    prescribed speed, flat) in one :func:`skidsteer.batch.simulate_batch` call at
    each of ``--batch-settings`` (``METHOD:RTOL:ATOL``, comma-separated), each in a fresh
    process (its peak RSS is the batch's): wall time (best of ``--batch-repeat``), peak RSS, evaluations per run and
    the cost per evaluation, and ``--check`` randomly chosen runs against tight references.
``interleaved``
    The issue's headline ratios for ``slip`` (scipy LSODA, compiled ROS as used and its
    stepping alone, MuJoCo's C rollout), each timed once a round for ``--rounds`` rounds and
    the ratio taken within each round: robust to a shared machine's drift.
``startup``
    ``import skidsteer`` (``python -X importtime``, and wall time in a fresh process), and the
    first compiled ``slip`` run in a fresh process with an empty numba cache (compilation)
    and again with that cache warm.

Not part of the unit tests (speed targets are checked here, side by side, never in tests).
"""

from __future__ import annotations

import argparse
import concurrent.futures as cf
import json
import math
import os
import platform
import resource
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

import skidsteer as ss
from skidsteer import batch
from skidsteer.physics.drive import ConstantTorque, PrescribedSpeed, SpeedCommand
from skidsteer.scenarios import get as get_scenario

MODELS = ("coulomb", "slip")
SCENARIOS = ("curve", "straight")
SCIPY_METHODS = ("RK45", "LSODA", "Radau", "BDF", "DOP853")
TIGHT = {"rtol": 1e-9, "atol": 1e-12}
"""The tight reference's tolerances (compiled RK45, i.e. scipy's RK45 step for step)."""
AGREE_M = 1e-3
"""Agreement required of a "best" method with the tight reference, m (issue 10: 1 mm)."""
BIG_EVALS = 5 * 10**6
"""Evaluation cap of the tight references (stiff slip inputs take up to ~1e6 per 5 s)."""
ROOT = Path(__file__).resolve().parents[1]


def best_of(fn, repeat: int) -> tuple[float, object]:
    """Smallest wall time (s) of ``repeat`` calls (at least one; a call over 5 s is not
    repeated), and the last result."""
    times, out = [], None
    for _ in range(max(1, repeat)):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
        if times[-1] > 5.0:
            break
    return min(times), out


def end_xy(tr) -> np.ndarray:
    return np.asarray(tr.states[-1, :2], dtype=float)


def dist(a, b) -> float:
    return float(np.hypot(*(np.asarray(a) - np.asarray(b))))


# ---- single runs --------------------------------------------------------------------------

def single(args) -> dict:
    from skidsteer.backends.mujoco import rollout_baseline

    v = ss.pioneer3at()
    rows = {}
    for scen in SCENARIOS:
        sc = get_scenario(scen)
        for model in MODELS:
            key = f"{model}/{scen}"
            r = {}
            ref = ss.simulate(v, scen, model=model, backend="compiled", method="RK45",
                              max_evaluations=BIG_EVALS, **TIGHT)
            ref_xy = end_xy(ref)
            with warnings.catch_warnings():  # overflow in scipy's num_jac step search
                warnings.simplefilter("ignore", RuntimeWarning)
                rad = ss.simulate(v, scen, model=model, method="Radau",
                                  max_evaluations=BIG_EVALS, **TIGHT)
            r["reference"] = {"end_xy": ref_xy.tolist(),
                              "radau_1e-9_minus_reference_m": dist(end_xy(rad), ref_xy)}

            def timed(name, fn, r=r, key=key, ref_xy=ref_xy):
                try:
                    wall, tr = best_of(fn, args.repeat)
                except ss.SimulationError as e:
                    r[name] = {"failed": str(e).split(" (")[0]}
                    print(f"  {key:16s} {name:22s} failed: {r[name]['failed']}", flush=True)
                    return
                r[name] = {"wall_s": wall, "error_m": dist(end_xy(tr), ref_xy),
                           "evaluations": tr.settings.get("evaluations")}
                print(f"  {key:16s} {name:22s} {wall * 1e3:10.2f} ms  "
                      f"err {r[name]['error_m']:.2e} m", flush=True)

            default = ss.models.get(model).method_for(sc.inputs.mode, v)
            for m in SCIPY_METHODS:
                timed(f"scipy {m}", lambda m=m, scen=scen, model=model: ss.simulate(
                    v, scen, model=model, method=m))
            r["scipy default"] = dict(r[f"scipy {default}"], method=default)
            ok = [m for m in SCIPY_METHODS if r[f"scipy {m}"].get("error_m", 1.0) <= AGREE_M]
            best = min(ok, key=lambda m: r[f"scipy {m}"]["wall_s"])
            r["scipy best"] = dict(r[f"scipy {best}"], method=best)
            for m in ("RK45", "ROS"):
                t0 = time.perf_counter()
                try:
                    ss.simulate(v, scen, model=model, backend="compiled", method=m)
                except ss.SimulationError:
                    pass  # recorded by timed() below
                r[f"first call compiled {m}_s"] = time.perf_counter() - t0
                timed(f"compiled {m}", lambda m=m, scen=scen, model=model: ss.simulate(
                    v, scen, model=model, backend="compiled", method=m))
            m, rtol, atol = batch_settings(args)[-1]
            timed(f"compiled {m} rtol {rtol:g}", lambda m=m, rtol=rtol, atol=atol, scen=scen,
                  model=model: ss.simulate(v, scen, model=model, backend="compiled", method=m,
                                           rtol=rtol, atol=atol))
            steps = round(sc.duration / 0.002)
            start = rollout_baseline(v, sc.terrain, side_torques=sc.inputs(0.0), n_steps=1)
            x0 = start.states[0, 1:3]

            walls = []
            for _ in range(max(1, args.repeat)):
                b = rollout_baseline(v, sc.terrain, side_torques=sc.inputs(0.0), n_steps=steps)
                walls.append(b.wall_time)
            r["mujoco defaults (C rollout)"] = {
                "wall_s": min(walls), "steps": steps, "timestep_s": b.timestep,
                "model_difference_m": dist(b.states[0, 1:3] - x0, ref_xy)}
            print(f"  {key:16s} {'mujoco defaults':22s} {min(walls) * 1e3:10.2f} ms", flush=True)
            wall, tr = best_of(lambda scen=scen, model=model: ss.simulate(
                v, scen, model=model, backend="mujoco"),
                               min(args.repeat, 3))
            r["mujoco backend"] = {"wall_s": wall, "model_difference_m":
                                   dist(tr.plane_xy[-1], ref_xy)}
            print(f"  {key:16s} {'mujoco backend':22s} {wall * 1e3:10.2f} ms", flush=True)
            fastest = min((k for k in ("compiled RK45", "compiled ROS") if "wall_s" in r[k]),
                          key=lambda k: r[k]["wall_s"])
            r["compiled stepping only"] = dict(
                stepping_only(v, scen, model, fastest.split()[1], max(args.repeat, 5)),
                method=fastest.split()[1])
            r["ratios"] = {
                "fastest compiled": fastest,
                "best_scipy_over_compiled": r["scipy best"]["wall_s"] / r[fastest]["wall_s"],
                "default_scipy_over_compiled": (r["scipy default"]["wall_s"]
                                                / r[fastest]["wall_s"]),
                "mujoco_defaults_over_compiled": (r["mujoco defaults (C rollout)"]["wall_s"]
                                                  / r[fastest]["wall_s"]),
                "mujoco_defaults_over_compiled_stepping": (
                    r["mujoco defaults (C rollout)"]["wall_s"]
                    / r["compiled stepping only"]["wall_s"]),
                "mujoco_backend_over_compiled": r["mujoco backend"]["wall_s"]
                / r[fastest]["wall_s"]}
            rows[key] = r
    return rows


def stepping_only(v, scen: str, model: str, method: str, repeat: int) -> dict:
    """The compiled integration kernel alone (no output reconstruction, no Trajectory), set
    up as :func:`skidsteer.backends.compiled.run_model` does: the counterpart of MuJoCo's
    C rollout, which is timed as its stepping call alone. Best of ``repeat``."""
    from skidsteer import integrate as _integrate
    from skidsteer.backends import compiled, evaluation_cap
    from skidsteer.backends.common import time_grid

    m = ss.models.get(model)
    run = ss.scenarios.prepare_run(v, scen, None, None, None, None)
    inputs, duration = run.inputs, float(run.duration)
    ctx = compiled.context(inputs, m.params(run.vehicle, run.terrain, None))
    x0 = m.initial_state(run.initial, run.terrain, run.vehicle)
    edges = np.array([0.0] + [b for b in inputs.breakpoints if 0 < b < duration] + [duration])
    ts = np.unique(np.concatenate([time_grid(0.0, duration, 0.01), edges]))
    rtol, atol = m.tolerances
    out = np.empty((len(ts), len(x0)))
    stats = np.zeros(_integrate.N_STATS)
    cap = evaluation_cap(duration, None)
    compiled.integrator(m, method)  # compiled (or loaded) outside the timing

    def call():
        stats[:] = 0.0
        return compiled.run_kernel(m, method, ctx, x0, edges, ts, out, stats, rtol=rtol,
                                   atol=atol, cap=cap)

    call()
    wall, status = best_of(call, repeat)
    return {"wall_s": wall, "evaluations": int(stats[_integrate.EVALS]), "ok": int(status) == 0}


def interleaved(args) -> dict:
    """The issue's headline ratios for the ``slip`` model, robust to a shared machine's drift:
    ``--rounds`` rounds, each timing once, back to back, scipy's best method for the model
    (LSODA, from the single part), the compiled run as used (``simulate``), its stepping
    alone and MuJoCo's C rollout at its defaults; the ratios are taken within each round and
    their median and range reported (consecutive best-of timings of one method, then the
    next, fold the machine's drift into the ratio)."""
    from skidsteer.backends.mujoco import rollout_baseline

    v = ss.pioneer3at()
    out = {}
    for scen in SCENARIOS:
        sc = get_scenario(scen)
        steps = round(sc.duration / 0.002)
        calls = {
            "scipy LSODA": lambda scen=scen: ss.simulate(v, scen, model="slip",
                                                         method="LSODA"),
            "compiled ROS": lambda scen=scen: ss.simulate(v, scen, model="slip",
                                                          backend="compiled", method="ROS"),
            "compiled ROS stepping": lambda scen=scen: stepping_only(v, scen, "slip", "ROS", 1),
            "mujoco rollout": lambda sc=sc, steps=steps: rollout_baseline(
                v, sc.terrain, side_torques=sc.inputs(0.0), n_steps=steps),
        }
        for fn in calls.values():
            fn()  # compile, load caches
        walls = {k: [] for k in calls}
        for _ in range(args.rounds):
            for k, fn in calls.items():
                t0 = time.perf_counter()
                res = fn()
                wall = time.perf_counter() - t0
                if k == "compiled ROS stepping":
                    wall = res["wall_s"]
                elif k == "mujoco rollout":
                    wall = res.wall_time
                walls[k].append(wall)
        w = {k: np.array(x) for k, x in walls.items()}
        ratios = {
            "LSODA / compiled": w["scipy LSODA"] / w["compiled ROS"],
            "MuJoCo rollout / compiled": w["mujoco rollout"] / w["compiled ROS"],
            "MuJoCo rollout / compiled stepping": w["mujoco rollout"]
            / w["compiled ROS stepping"]}
        out[f"slip/{scen}"] = {
            "median_wall_s": {k: float(np.median(x)) for k, x in w.items()},
            "ratios": {k: {"median": float(np.median(r)), "min": float(r.min()),
                           "max": float(r.max())} for k, r in ratios.items()}}
        print(f"  slip/{scen}: " + ", ".join(
            f"{k} {np.median(r):.1f}x [{r.min():.1f}, {r.max():.1f}]"
            for k, r in ratios.items()), flush=True)
    return out


# ---- random inputs ------------------------------------------------------------------------

def random_cases(n: int, rng) -> list[dict]:
    """``n`` torque pairs and ``n`` speed pairs (each prescribed and PI), flat and sloped."""
    cases = []
    for kind in ("torque", "speed"):
        for _ in range(n):
            a, b = (rng.uniform(-10, 10, 2) if kind == "torque" else rng.uniform(-1, 1, 2))
            slope, az = math.radians(rng.uniform(0, 15)), rng.uniform(0, 2 * math.pi)
            modes = ("torque",) if kind == "torque" else ("pid", "speed")
            for mode in modes:
                for terrain in (ss.FLAT, ss.Plane(math.tan(slope), az)):
                    cases.append({"mode": mode, "left": float(a), "right": float(b),
                                  "slope_deg": math.degrees(math.atan(terrain.slope)),
                                  "uphill": terrain.uphill, "terrain": terrain})
    return cases


def schedule(c):
    cls = {"torque": ConstantTorque, "pid": SpeedCommand.constant,
           "speed": PrescribedSpeed.constant}[c["mode"]]
    return cls(c["left"], c["right"])


def _reference(c, model):
    """Tight reference: RK45 at rtol 1e-9; where it stalls, ROS at the same tolerances; NaN
    (counted as a missing reference) where both stall."""
    for method in ("RK45", "ROS"):
        try:
            return _batch_one(c, model, method, TIGHT["rtol"], TIGHT["atol"])
        except ss.SimulationError:
            continue
    return np.full(2, np.nan), "no reference"


def _batch_one(c, model, method, rtol, atol):
    r = batch.simulate_batch(ss.pioneer3at(), None, inputs=[schedule(c)], model=model,
                             terrain=c["terrain"], duration=5.0, output_dt=5.0, method=method,
                             rtol=rtol, atol=atol, parallel=False, max_evaluations=BIG_EVALS)
    return r.end_states[0, :2], r.evaluations[0]


def _single_one(c, model, method):
    """End position and evaluations of one compiled run at the default settings, or NaN and
    the reason where it fails (e.g. RK45 stalls on a stiff run: the default evaluation cap)."""
    try:
        tr = ss.simulate(ss.pioneer3at(), inputs=schedule(c), model=model, terrain=c["terrain"],
                         duration=5.0, output_dt=5.0, backend="compiled", method=method)
    except ss.SimulationError as e:
        return np.full(2, np.nan), str(e)
    return end_xy(tr), tr.settings["evaluations"]


def pooled(fn, items, workers):
    """``fn`` over ``items`` on ``workers`` threads (the compiled kernels release the GIL)."""
    with cf.ThreadPoolExecutor(workers) as ex:
        return list(ex.map(fn, items))


def summary(err) -> dict:
    """Max, 99th percentile, median of the errors of the runs that finished; failures counted."""
    err = np.asarray(err, dtype=float)
    done = err[np.isfinite(err)]
    return {"n": int(err.size), "failed": int(err.size - done.size),
            "max_m": float(done.max()) if done.size else math.nan,
            "p99_m": float(np.percentile(done, 99)) if done.size else math.nan,
            "median_m": float(np.median(done)) if done.size else math.nan,
            "over_1mm": int((done > AGREE_M).sum())}


def accuracy(args) -> dict:
    rng = np.random.default_rng(args.seed)
    cases = random_cases(args.random, rng)
    out = {"cases": len(cases), "seed": args.seed, "settings": {}}
    for model in args.models.split(","):
        t0 = time.perf_counter()
        refs = pooled(lambda c, model=model: _reference(c, model), cases, args.workers)
        print(f"  {model}: {len(cases)} tight references in {time.perf_counter() - t0:.0f} s",
              flush=True)
        ref_xy = np.array([r[0] for r in refs])
        out[f"references missing ({model})"] = int(np.isnan(ref_xy[:, 0]).sum())
        runs = {f"compiled {m} ({model})": lambda c, m=m, model=model: _single_one(c, model, m)
                for m in ("RK45", "ROS")}
        if model == "slip":
            for m, rtol, atol in batch_settings(args):
                runs[f"batch {m} rtol {rtol:g} atol {atol:g} (slip)"] = (
                    lambda c, m=m, rtol=rtol, atol=atol: _batch_one(c, "slip", m, rtol, atol))
        for name, fn in runs.items():
            res = pooled(fn, cases, args.workers)
            err = np.hypot(*(np.array([r[0] for r in res]) - ref_xy).T)
            s = summary(err)
            done = [r[1] for r in res if not isinstance(r[1], str)]
            s["evaluations_mean"] = float(np.mean(done)) if done else math.nan
            s["failures"] = sorted({r[1].split(" at t")[0] for r in res if isinstance(r[1], str)})
            s["failed_by_mode"] = {m: sum(1 for r, c in zip(res, cases)
                                          if isinstance(r[1], str) and c["mode"] == m)
                                   for m in ("torque", "pid", "speed")}
            s["by_mode_max_m"] = {f"{m} {'flat' if f else 'sloped'}": float(np.nanmax([
                e for e, c in zip(err, cases) if c["mode"] == m and (c["slope_deg"] == 0) == f]
                + [-1.0])) for m in ("torque", "pid", "speed") for f in (True, False)}
            worst = cases[int(np.nanargmax(np.where(np.isfinite(err), err, -1.0)))]
            s["worst_case"] = {k: v for k, v in worst.items() if k != "terrain"}
            out["settings"][name] = s
            print(f"  {name:44s} max {s['max_m']:.2e} m  p99 {s['p99_m']:.2e} m  "
                  f"({s['over_1mm']} over 1 mm, {s['failed']} failed)", flush=True)
    return out


# ---- the 10,000-run batch -----------------------------------------------------------------

def batch_inputs(n, rng):
    out = []
    for i in range(n):
        k = i % 3
        if k == 0:
            out.append(ConstantTorque(*rng.uniform(-10, 10, 2)))
        elif k == 1:
            out.append(SpeedCommand.constant(*rng.uniform(-1, 1, 2)))
        else:
            out.append(PrescribedSpeed.constant(*rng.uniform(-1, 1, 2)))
    return out


def rhs_cost_us(model: str) -> float:
    """Compiled cost of one derivative evaluation (schedule lookup + ``rhs``), µs, on a
    state in motion with a torque command (mean of 10^5 calls)."""
    import numba

    from skidsteer.backends import compiled

    m = ss.models.get(model)
    k = compiled.kernels(m)
    run = ss.scenarios.prepare_run(ss.pioneer3at(), "curve", None, None, None, None)
    ctx = compiled.context(run.inputs, m.params(run.vehicle, run.terrain, None))
    tr = ss.simulate(run.vehicle, "curve", model=model, backend="compiled", method="RK45")
    y = np.ascontiguousarray(tr.states[len(tr.t) // 2])

    @numba.njit
    def loop(deriv, ctx, y, out, n):
        s = 0.0
        for i in range(n):
            y[0] += 1e-12
            deriv(0.0, y, out, ctx)
            s += out[3]
        return s

    out = np.empty_like(y)
    loop(k.derivative, ctx, y, out, 10)
    n = 100_000
    wall, _ = best_of(lambda: loop(k.derivative, ctx, y, out, n), 3)
    return wall / n * 1e6


def batch_worker(args) -> dict:
    """The 10,000-run measurement (run in a fresh process: its peak RSS is the batch's)."""
    rng = np.random.default_rng(args.seed + 1)
    inputs = batch_inputs(args.batch, rng)
    v = ss.pioneer3at()
    (m, rtol, atol), = batch_settings(args)
    kw = {"model": "slip", "duration": 5.0, "output_dt": 5.0, "method": m, "rtol": rtol,
          "atol": atol}
    rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    t0 = time.perf_counter()
    batch.simulate_batch(v, None, inputs=inputs[:2], **kw)
    first = time.perf_counter() - t0
    walls = []
    for _ in range(max(1, args.batch_repeat)):
        t0 = time.perf_counter()
        res = batch.simulate_batch(v, None, inputs=inputs, **kw)
        walls.append(time.perf_counter() - t0)
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024  # KiB on Linux
    wall = min(walls)
    ev = res.evaluations
    cores = len(os.sched_getaffinity(0))
    pick = np.sort(rng.choice(args.batch, size=min(args.check, args.batch), replace=False))
    t0 = time.perf_counter()
    ref = batch.simulate_batch(v, None, inputs=[inputs[i] for i in pick], model="slip",
                               duration=5.0, output_dt=5.0, method="RK45",
                               max_evaluations=BIG_EVALS, **TIGHT)
    ref_wall = time.perf_counter() - t0
    err = np.hypot(*(res.end_states[pick, :2] - ref.end_states[:, :2]).T)
    modes = ("torque", "pid", "speed")
    return {
        "runs": args.batch, "duration_s": 5.0, "inputs": "thirds: torque U(-10,10) N*m, PI "
        "speed U(-1,1) m/s, prescribed speed U(-1,1) m/s; flat", **kw,
        "wall_s": wall, "walls_s": walls, "first_call_s": first, "cores": cores,
        "peak_rss_mib": rss, "rss_before_batch_mib": rss0,
        "evaluations_per_run_mean": float(ev.mean()),
        "evaluations_per_run_by_mode": {m: float(ev[i::3].mean()) for i, m in enumerate(modes)},
        "evaluations_total": float(ev.sum()),
        "core_us_per_evaluation": wall * cores / ev.sum() * 1e6,
        "rhs_us_per_evaluation": rhs_cost_us("slip"),
        "checked": summary(err), "checked_indices_seed": args.seed + 1,
        "checked_by_mode_max_m": {m: float(err[pick % 3 == i].max()) if (pick % 3 == i).any()
                                  else None for i, m in enumerate(modes)},
        "reference_wall_s": ref_wall}


def batch_settings(args) -> list[tuple[str, float, float]]:
    out = []
    for item in args.batch_settings.split(","):
        m, rtol, atol = item.split(":")
        if m not in batch.METHODS:
            raise SystemExit(f"--batch-settings: method {m!r} is not one of {batch.METHODS}")
        out.append((m, float(rtol), float(atol)))
    return out


def run_batch(args) -> list[dict]:
    out = []
    for m, rtol, atol in batch_settings(args):
        cmd = [sys.executable, __file__, "-", "--batch-worker", "--batch", str(args.batch),
               "--batch-settings", f"{m}:{rtol!r}:{atol!r}", "--batch-repeat",
               str(args.batch_repeat), "--check", str(args.check), "--seed", str(args.seed)]
        p = subprocess.run(cmd, capture_output=True, text=True, check=True)
        out.append(json.loads(p.stdout.strip().splitlines()[-1]))
        b = out[-1]
        print(f"  {m} rtol {rtol:g} atol {atol:g}: {b['wall_s']:.2f} s, "
              f"{b['peak_rss_mib']:.0f} MiB, checked max {b['checked']['max_m']:.2e} m",
              flush=True)
    return out


# ---- start-up -----------------------------------------------------------------------------

FIRST_RUN = ("import time; t0 = time.perf_counter(); import skidsteer as ss; "
             "t1 = time.perf_counter(); ss.simulate(ss.pioneer3at(), 'curve', model='slip', "
             "backend='compiled', method='{m}'); t2 = time.perf_counter(); "
             "print(t1 - t0, t2 - t1)")


def startup(args) -> dict:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(ROOT / "src"),
                                                      env.get("PYTHONPATH")]))
    p = subprocess.run([sys.executable, "-X", "importtime", "-c", "import skidsteer"],
                       capture_output=True, text=True, env=env, check=True)
    last = [ln for ln in p.stderr.splitlines() if ln.rstrip().endswith("| skidsteer")][-1]
    importtime = int(last.split("|")[1]) * 1e-6
    walls = []
    for _ in range(3):
        p = subprocess.run([sys.executable, "-c", ("import time; t = time.perf_counter(); "
                            "import skidsteer, sys; print(time.perf_counter() - t, "
                            "sorted({m.split('.')[0] for m in sys.modules} & {'scipy', "
                            "'matplotlib', 'numba', 'mujoco', 'pandas', 'dask'}))")],
                           capture_output=True, text=True, env=env, check=True)
        walls.append(float(p.stdout.split()[0]))
        heavy = p.stdout.split(None, 1)[1].strip()
    out = {"import_importtime_s": importtime, "import_wall_s": min(walls),
           "heavy_modules_after_import": heavy, "first_run": {}}
    with tempfile.TemporaryDirectory() as cache:
        env["NUMBA_CACHE_DIR"] = cache
        for m in ("RK45", "ROS"):
            for label in ("cold cache (compiles)", "warm cache"):
                p = subprocess.run([sys.executable, "-c", FIRST_RUN.format(m=m)],
                                   capture_output=True, text=True, env=env, check=True)
                imp, run = (float(x) for x in p.stdout.split())
                out["first_run"][f"slip {m}, {label}"] = {"import_s": imp, "first_run_s": run}
                print(f"  first compiled slip {m} run, {label}: {run:.2f} s "
                      f"(import {imp:.2f} s)", flush=True)
    return out


# ---- report -------------------------------------------------------------------------------

def ms(s):
    return f"{s * 1e3:.3g} ms" if s < 1 else f"{s:.3g} s"


def mm(m):
    return f"{m * 1e3:.2g} mm" if m >= 1e-4 else f"{m * 1e3:.1e} mm"


def markdown(rep) -> str:
    out = []
    if "single" in rep:
        out += [("### Single runs (5 s simulated, best of "
                f"{rep['args']['repeat']}; error: end position vs rtol 1e-9 reference)"), "",
                "| model / run | path | wall | evaluations | error |", "|---|---|---|---|---|"]
        for key, r in rep["single"].items():
            def row(name, label=None, err="error_m", r=r, key=key):
                x = r[name]
                if "failed" in x:
                    out.append(f"| {key} | {label or name} | failed: {x['failed']} | | |")
                    return
                out.append(f"| {key} | {label or name} | {ms(x['wall_s'])} | "
                           f"{x.get('evaluations', x.get('steps', ''))} | "
                           f"{mm(x[err]) if err in x else ''} |")
            row("scipy default", f"scipy {r['scipy default']['method']} (model default)")
            for m in SCIPY_METHODS:
                if m != r["scipy default"]["method"]:
                    row(f"scipy {m}", f"scipy {m}" + (" **(best)**" if m == r["scipy best"][
                        "method"] else ""))
            row("compiled RK45")
            row("compiled ROS")
            for name in r:
                if name.startswith("compiled ") and " rtol " in name:
                    row(name, f"{name} (the batch's all-terrain tolerance)")
            row("compiled stepping only", f"compiled {r['compiled stepping only']['method']}"
                " stepping alone (as MuJoCo's rollout is timed)", err="none")
            row("mujoco defaults (C rollout)", "MuJoCo defaults, C rollout (steps)",
                "model_difference_m")
            row("mujoco backend", "MuJoCo backend (model difference)", "model_difference_m")
        out += ["", ("| model / run | best scipy | compiled | best scipy / compiled | "
                "default scipy / compiled | MuJoCo defaults / compiled | MuJoCo defaults / compiled "
                "stepping | MuJoCo backend / compiled | reference: Radau 1e-9 − RK45 1e-9 |"),
                "|---|---|---|---|---|---|---|---|---|"]
        for key, r in rep["single"].items():
            q = r["ratios"]
            out.append(f"| {key} | {r['scipy best']['method']} | {q['fastest compiled']} | "
                       f"{q['best_scipy_over_compiled']:.1f}× | "
                       f"{q['default_scipy_over_compiled']:.1f}× | "
                       f"{q['mujoco_defaults_over_compiled']:.1f}× | "
                       f"{q['mujoco_defaults_over_compiled_stepping']:.1f}× | "
                       f"{q['mujoco_backend_over_compiled']:.0f}× | "
                       f"{mm(r['reference']['radau_1e-9_minus_reference_m'])} |")
        out.append("")
    if "interleaved" in rep:
        out += [(f"### `slip` headline ratios, interleaved ({rep['args']['rounds']} rounds; "
                 "median [min, max] of the per-round ratio)"), "",
                ("| run | LSODA | compiled ROS | stepping alone | MuJoCo rollout | LSODA / "
                 "compiled | MuJoCo / compiled | MuJoCo / compiled stepping |"),
                "|---|---|---|---|---|---|---|---|"]
        for key, r in rep["interleaved"].items():
            w, q = r["median_wall_s"], r["ratios"]
            cells = [f"{q[k]['median']:.1f}× [{q[k]['min']:.1f}, {q[k]['max']:.1f}]"
                     for k in ("LSODA / compiled", "MuJoCo rollout / compiled",
                               "MuJoCo rollout / compiled stepping")]
            out.append(f"| {key} | {ms(w['scipy LSODA'])} | {ms(w['compiled ROS'])} | "
                       f"{ms(w['compiled ROS stepping'])} | {ms(w['mujoco rollout'])} | "
                       + " | ".join(cells) + " |")
        out.append("")
    if "accuracy" in rep:
        a = rep["accuracy"]
        out += [f"### Accuracy over {a['cases']} random runs per model (seed {a['seed']})", "",
                ("| setting | max error | 99th percentile | over 1 mm | failed (why) | "
                "mean evaluations |"), "|---|---|---|---|---|---|"]
        for name, s in a["settings"].items():
            why = f" ({'; '.join(s['failures'])}: {s['failed_by_mode']})" if s["failed"] else ""
            out.append(f"| {name} | {mm(s['max_m'])} | {mm(s['p99_m'])} | {s['over_1mm']} | "
                       f"{s['failed']}{why} | {s['evaluations_mean']:.0f} |")
        out.append("")
    if "batch" in rep:
        b0 = rep["batch"][0]
        out += [(f"### Batch: {b0['runs']:,} × 5 s `slip` runs, random inputs (flat), "
                f"{b0['cores']} cores"), "",
                ("| method | rtol / atol | wall | peak RSS | evaluations/run | core µs per "
                "evaluation (rhs alone) | checked | max error | p99 |"),
                "|---|---|---|---|---|---|---|---|---|"]
        for b in rep["batch"]:
            c = b["checked"]
            out.append(
                f"| {b['method']} | {b['rtol']:g} / {b['atol']:g} | {b['wall_s']:.2f} s | "
                f"{b['peak_rss_mib']:.0f} MiB | {b['evaluations_per_run_mean']:.0f} | "
                f"{b['core_us_per_evaluation']:.2f} ({b['rhs_us_per_evaluation']:.2f}) | "
                f"{c['n']} | {mm(c['max_m'])} | {mm(c['p99_m'])} |")
        out.append("")
    if "startup" in rep:
        s = rep["startup"]
        out += ["### Start-up", "", "| what | time |", "|---|---|",
                f"| `import skidsteer` (-X importtime, cumulative) | {ms(s['import_importtime_s'])} |",
                f"| `import skidsteer` (wall, fresh process) | {ms(s['import_wall_s'])} |"]
        for k, x in s["first_run"].items():
            out.append(f"| first compiled run, {k} | {ms(x['first_run_s'])} |")
        out.append("")
    return "\n".join(out)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("output", help="JSON file to write ('-' prints it)")
    p.add_argument("--md", help="also write the Markdown tables here")
    p.add_argument("--parts", default="single,interleaved,accuracy,batch,startup")
    p.add_argument("--models", default=",".join(MODELS),
                   help="models of the accuracy part (comma-separated)")
    p.add_argument("--rounds", type=int, default=21,
                   help="rounds of the interleaved part (each method once a round)")
    p.add_argument("--repeat", type=int, default=5, help="best of N single-run timings")
    p.add_argument("--random", type=int, default=50,
                   help="random torque pairs and random speed pairs (each)")
    p.add_argument("--batch", type=int, default=10_000)
    p.add_argument("--batch-settings", default="ROS:5e-4:1e-6,ROS:5e-5:1e-8",
                   help="METHOD:RTOL:ATOL,... of the batch (default: the loosest within 1 mm "
                   "on the flat; the loosest within 1 mm on slopes too)")
    p.add_argument("--batch-repeat", type=int, default=2)
    p.add_argument("--check", type=int, default=200,
                   help="batch runs checked against tight references")
    p.add_argument("--workers", type=int, default=len(os.sched_getaffinity(0)))
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--batch-worker", action="store_true", help=argparse.SUPPRESS)
    args = p.parse_args()
    if args.batch_worker:
        print(json.dumps(batch_worker(args)))
        return
    import mujoco
    import numba

    rep = {"args": vars(args), "machine": {
        "cpus": len(os.sched_getaffinity(0)), "python": platform.python_version(),
        "numpy": np.__version__, "scipy": __import__("scipy").__version__,
        "numba": numba.__version__, "mujoco": mujoco.__version__,
        "processor": platform.processor() or platform.machine(),
        "date": time.strftime("%Y-%m-%d")}}
    parts = args.parts.split(",")
    for part, fn in (("single", single), ("interleaved", interleaved), ("accuracy", accuracy),
                     ("batch", run_batch), ("startup", startup)):
        if part in parts:
            print(f"{part}:", flush=True)
            t0 = time.perf_counter()
            rep[part] = fn(args)
            print(f"  ({time.perf_counter() - t0:.0f} s)", flush=True)
    md = markdown(rep)
    print(md)
    text = json.dumps(rep, indent=2, default=float) + "\n"
    if args.output == "-":
        print(text)
    else:
        Path(args.output).write_text(text, encoding="utf-8")
    if args.md:
        Path(args.md).write_text(md + "\n", encoding="utf-8")


if __name__ == "__main__":
    main()
