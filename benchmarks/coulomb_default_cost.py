"""`coulomb`'s default method (stiff where the rims are driven: LSODA, compiled ROS34PW2)
against RK45 on the thesis runs, CPU side by side (docs/performance.md, issue 25).

For ``straight``, ``curve`` and ``incline`` on the compiled and the scipy backend: the best
of 20 (compiled) or 3 (scipy) CPU times of each, after a run that compiles or loads the
kernels, and their ratio. Usage::

    PYTHONPATH=src python benchmarks/coulomb_default_cost.py
"""
from __future__ import annotations

import time

import skidsteer as ss


def best_cpu(fn, repeats: int) -> float:
    fn()  # compile or load the cache
    best = float("inf")
    for _ in range(repeats):
        t = time.process_time()
        fn()
        best = min(best, time.process_time() - t)
    return best


def main() -> None:
    robot = ss.pioneer3at()
    for name in ("straight", "curve", "incline"):
        for backend, repeats in (("compiled", 20), ("scipy", 3)):
            runs = {}
            for label, kw in (("default", {}), ("RK45", {"method": "RK45"})):
                kw = {"model": "coulomb", "backend": backend, **kw}
                runs[label] = best_cpu(lambda kw=kw, name=name: ss.simulate(robot, name, **kw),
                                       repeats)
            print(f"{name:8s} {backend:8s} default / RK45 CPU {runs['default'] / runs['RK45']:.2f}"
                  f" ({runs['default']:.4f} s / {runs['RK45']:.4f} s)", flush=True)


if __name__ == "__main__":
    main()
