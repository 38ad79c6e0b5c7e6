"""body3d's cost: a compiled run on a flat heightmap against the compiled plane ``slip`` run
of the same scenario (measured side by side), and a batch of ``bumps`` runs.

Usage::

    PYTHONPATH=src python benchmarks/bench_body3d.py ratio [REPEATS]
    PYTHONPATH=src python benchmarks/bench_body3d.py batch [N] [DURATION_S]

``ratio``: the thesis's ``straight``, ``incline`` and ``curve`` runs, each on its Plane with
``slip`` and on a heightmap of the same ground (0.25 m cells; flat, or the incline's plane
sampled) with ``body3d``, both compiled at their default methods (ROS) and tolerances,
alternating, best of REPEATS (default 5) after a warm-up; prints each pair's wall times and
their ratio (target: at most 3). ``batch``: N (default 10,000) ``bumps`` runs, each its own
PI speed command (0.3-0.7 m/s a side, seed 7), compiled, on all cores; prints the wall and
CPU time, the runs per second and the evaluations per run.
"""
import os
import sys
import time

import numpy as np

import skidsteer as ss
from skidsteer import batch
from skidsteer.physics.terrain import Heightmap
from skidsteer.scenarios import get


def heightmap(tilted: bool) -> Heightmap:
    xs, ys = np.arange(-2.0, 6.01, 0.25), np.arange(-2.0, 2.01, 0.25)
    z = np.zeros((len(ys), len(xs))) + (np.tan(np.radians(10.0)) * xs[None, :] if tilted
                                        else 0.0)
    return Heightmap(z, 0.25, (-2.0, -2.0))


def best(fn, repeats):
    out = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t)
    return min(out)


def ratio(repeats: int) -> None:
    for name in ("straight", "incline", "curve"):
        hm = heightmap(name == "incline")
        def plane(name=name):
            return ss.simulate(scenario=name, model="slip", backend="compiled")

        def body(name=name, hm=hm):
            return ss.simulate(scenario=name, model="body3d", terrain=hm, backend="compiled")

        plane(), body()  # compile or load the cache
        tp, tb = [], []
        for _ in range(repeats):  # alternate, so that load drifts hit both
            tp.append(best(plane, 1))
            tb.append(best(body, 1))
        print(f"{name:9s} slip on its plane {1e3 * min(tp):7.2f} ms, body3d on a heightmap "
              f"{1e3 * min(tb):7.2f} ms: ratio {min(tb) / min(tp):.2f}")


def batch_run(n: int, duration: float | None) -> None:
    sc = get("bumps")
    rng = np.random.default_rng(7)
    v = ss.pioneer3at()
    batch.simulate_batch(v, scenario=sc, inputs=[ss.SpeedCommand.constant(0.5, 0.5)] * 2,
                         duration=0.2, model="body3d", method="ROS")  # compile
    speeds = rng.uniform(0.3, 0.7, (n, 2))
    sched = [ss.SpeedCommand.constant(float(a), float(b)) for a, b in speeds]
    t, c = time.perf_counter(), time.process_time()
    r = batch.simulate_batch(v, scenario=sc, inputs=sched, duration=duration, model="body3d",
                             method="ROS")
    wall, cpu = time.perf_counter() - t, time.process_time() - c
    cores = len(os.sched_getaffinity(0))
    print(f"{n} body3d bumps runs of {duration or sc.duration:g} s on {cores} cores: {wall:.1f} s "
          f"wall, {cpu:.1f} s CPU, {n / wall:.1f} runs/s; evaluations per run "
          f"{np.mean(r.evaluations):.0f} (max {np.max(r.evaluations):.0f})")


if __name__ == "__main__":
    what = sys.argv[1] if len(sys.argv) > 1 else "ratio"
    if what == "ratio":
        ratio(int(sys.argv[2]) if len(sys.argv) > 2 else 5)
    else:
        batch_run(int(sys.argv[2]) if len(sys.argv) > 2 else 10_000,
                  float(sys.argv[3]) if len(sys.argv) > 3 else None)
