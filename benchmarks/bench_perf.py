"""Time the Coulomb model's reference, compiled and MuJoCo paths, and the 10,000-run batch.

Usage: ``python benchmarks/bench_perf.py OUT.json [--repeat 3] [--batch 10000] [--dt 0.001]
[--output-dt 5]``.
Single runs: the curve scenario (5 s simulated) with (a) ``simulate`` (pure-Python RHS
through scipy's RK45), (b) ``fast.simulate_fast`` (compiled RHS and RK45), (c) the MuJoCo
backend when installed; best wall time of ``--repeat`` runs, RHS evaluations per second and
peak traced memory (tracemalloc). Batch: ``--batch`` curve runs with RK4 at ``--dt``, wall time
and the process's peak RSS. Compilation is done (or loaded from cache) before timing.
Not part of the unit tests.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import resource
import time
import tracemalloc

import numpy as np

import skidsteer as ss
from skidsteer import batch, fast


def best(fn, repeat: int) -> tuple[float, object]:
    """Smallest wall time (s) of ``repeat`` calls, and the last result."""
    times, out = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return min(times), out


def peak_traced(fn) -> float:
    """Peak Python-allocated memory of one call, MiB."""
    tracemalloc.start()
    fn()
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    return peak / 2**20


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("output", help="JSON file to write")
    p.add_argument("--repeat", type=int, default=3)
    p.add_argument("--batch", type=int, default=10_000)
    p.add_argument("--dt", type=float, default=1e-3, help="batch RK4 step, s")
    p.add_argument("--output-dt", type=float, default=5.0,
                   help="batch sample spacing, s (default 5: end states only, so the RK4 steps "
                   "need not land on a finer grid)")
    args = p.parse_args()
    v = ss.pioneer3at()
    fast.simulate_fast(v, "curve")  # compile or load the cache
    batch.simulate_batch(v, "curve", {"mass.mass": [12.0]}, dt=args.dt)
    runs = {"reference": lambda: ss.simulate(v, "curve"),
            "compiled": lambda: fast.simulate_fast(v, "curve")}
    try:
        import mujoco

        runs["mujoco"] = lambda: ss.simulate(v, "curve", backend="mujoco")
    except ImportError:
        mujoco = None
    single = {}
    for name, fn in runs.items():
        wall, tr = best(fn, args.repeat)
        evals = tr.settings["evaluations"]
        single[name] = {"wall_s": wall, "evaluations": evals,
                        "evaluations_per_s": evals / wall, "peak_traced_mib": peak_traced(fn)}
        print(f"{name:9s} {wall * 1e3:9.2f} ms  {evals:6d} evals  {evals / wall:12.0f} evals/s  "
              f"peak {single[name]['peak_traced_mib']:.1f} MiB")
    ratios = {f"{k}_over_compiled": single[k]["wall_s"] / single["compiled"]["wall_s"]
              for k in single if k != "compiled"}
    for k, r in ratios.items():
        print(f"{k}: {r:.1f}x")
    rng = np.random.default_rng(0)
    mu = rng.normal(0.506, 0.02, args.batch)
    t0 = time.perf_counter()
    res = batch.simulate_batch(v, "curve", {"tyre.friction_coefficient": mu}, dt=args.dt,
                               output_dt=args.output_dt)
    wall = time.perf_counter() - t0
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024  # KiB on Linux
    steps = math.ceil(5.0 / args.dt - 1e-9)
    b = {"runs": args.batch, "dt_s": args.dt, "output_dt_s": args.output_dt, "wall_s": wall,
         "peak_rss_mib": rss,
         "evaluations_per_s": args.batch * steps * 4 / wall,
         "end_x_mean": float(res.end_states[:, 0].mean())}
    print(f"batch     {args.batch} runs at dt {args.dt:g} s: {wall:.2f} s, peak RSS {rss:.0f} MiB, "
          f"{b['evaluations_per_s']:.3g} evals/s")
    report = {"scenario": "curve", "duration_s": 5.0, "single": single, "ratios": ratios,
              "batch": b, "cpus": os.cpu_count(), "python": platform.python_version(),
              "numba": __import__("numba").__version__,
              "mujoco": mujoco.__version__ if mujoco else None,
              "machine": platform.processor() or platform.machine()}
    with open(args.output, "w", encoding="utf-8") as f:
        json.dump(report, f, indent=2)
        f.write("\n")
    print(f"wrote {args.output}")


if __name__ == "__main__":
    main()
