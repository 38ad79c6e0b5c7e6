"""Time the analytic and the MuJoCo backend side by side on the same scenario.

Usage: ``python benchmarks/bench_backends.py OUT.json [--scenario curve] [--duration 5]
[--repeat 3]``. Prints the best wall time of each (s), the ratio MuJoCo / analytic, and writes
the same as JSON. Not part of the unit tests.
"""

from __future__ import annotations

import argparse
import json
import platform
import time

import skidsteer as ss
from skidsteer.mujoco_backend import simulate_mujoco


def best_time(fn, repeat: int) -> float:
    """Smallest wall-clock time (s) of ``repeat`` calls of ``fn``."""
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("output", help="JSON file to write")
    p.add_argument("--scenario", default="curve")
    p.add_argument("--duration", type=float, default=5.0, help="simulated time, s")
    p.add_argument("--repeat", type=int, default=3)
    args = p.parse_args()
    vehicle = ss.pioneer3at()
    runs = {
        "analytic": lambda: ss.simulate(vehicle, args.scenario, duration=args.duration),
        "mujoco": lambda: simulate_mujoco(vehicle, args.scenario, duration=args.duration),
    }
    result = {name: best_time(fn, args.repeat) for name, fn in runs.items()}
    import mujoco

    report = {"scenario": args.scenario, "duration_s": args.duration, "repeat": args.repeat,
              "wall_s": result, "ratio_mujoco_over_analytic": result["mujoco"] / result["analytic"],
              "mujoco_version": mujoco.__version__, "python": platform.python_version(),
              "machine": platform.processor() or platform.machine()}
    for name, t in result.items():
        print(f"{name:9s} {t:8.3f} s  ({args.duration / t:7.1f}x real time)")
    print(f"ratio mujoco / analytic: {report['ratio_mujoco_over_analytic']:.2f}")
    with open(args.output, "w", encoding="utf-8") as f:
        json.dump(report, f, indent=2)
        f.write("\n")
    print(f"wrote {args.output}")


if __name__ == "__main__":
    main()
