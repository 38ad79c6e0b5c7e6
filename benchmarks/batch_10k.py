"""10,000 × 5 s `slip` runs with random inputs, timed on all cores, a random sample checked.

Five groups of 2000 runs, each group on its own random slope (0–15°) and heading, each run
its own random constant side torques in ±8 N·m, the compiled batch with the Rosenbrock method
(ROS34PW2) at the given tolerances. 20 runs of each group are checked against single compiled
runs at rtol 1e-10 (the end-position error, m); with ``all``, every one of the 10,000 runs is
checked, against the same compiled batch at rtol 1e-10, atol 1e-12 (after the timing and the
memory reading). Usage::

    PYTHONPATH=src python benchmarks/batch_10k.py 2e-5 1e-9         # rtol atol
    PYTHONPATH=src python benchmarks/batch_10k.py 2e-5 1e-9 all     # every run checked

Prints the wall time of the 10,000 runs (batches only, after a warm-up compile) and their
process CPU time (on a shared machine, the CPU time per core is about the wall time the batch
takes with the cores to itself), the largest and 99th-percentile error of the checked runs and
the peak resident memory.
"""
import os
import resource
import sys
import time

import numpy as np

import skidsteer as ss
from skidsteer import batch

RT, AT = float(sys.argv[1]), float(sys.argv[2])
CHECK_ALL = sys.argv[3:4] == ["all"]
rng = np.random.default_rng(7)
v = ss.pioneer3at()
batch.simulate_batch(v, inputs=[ss.ConstantTorque(1.0, 2.0)] * 2, duration=0.5, model="slip",
                     method="ROS", rtol=RT, atol=AT)  # compile or load the cache
total = cpu = 0.0
errs = []
groups = []
for g in range(5):
    slope = float(rng.uniform(0, 15)); head = float(rng.uniform(-np.pi, np.pi))
    n = 2000
    tq = rng.uniform(-8, 8, (n, 2))
    sched = [ss.ConstantTorque(float(a), float(b)) for a, b in tq]
    terr = ss.Plane.from_degrees(slope)
    init = ss.InitialState(heading=head)
    t, c = time.perf_counter(), time.process_time()
    r = batch.simulate_batch(v, inputs=sched, duration=5.0, model="slip", method="ROS", rtol=RT, atol=AT, terrain=terr, initial=init)
    total += time.perf_counter() - t
    cpu += time.process_time() - c
    groups.append((sched, terr, init, r.end_states[:, :2].copy()))
    for i in rng.choice(n, 20, replace=False):
        ref = ss.simulate(v, inputs=sched[i], duration=5.0, model="slip", terrain=terr, initial=init, backend="compiled", method="ROS", rtol=1e-10, atol=1e-12, max_evaluations=5_000_000)
        errs.append(float(np.hypot(*(r.end_states[i, :2] - ref.plane_xy[-1]))))
print(f"10,000 slip runs (5 groups x 2000, random torques, slopes 0-15 deg, random headings): {total:.2f} s "
      f"wall, {cpu:.2f} s CPU ({cpu / len(os.sched_getaffinity(0)):.2f} s per core)")
print(f"checked {len(errs)}: max error {1e3*max(errs):.3f} mm, 99th pct {1e3*np.percentile(errs, 99):.3f} mm")
print("peak RSS MiB", resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024)
if CHECK_ALL:
    every = []
    for sched, terr, init, ends in groups:
        ref = batch.simulate_batch(v, inputs=sched, duration=5.0, model="slip", method="ROS",
                                   rtol=1e-10, atol=1e-12, terrain=terr, initial=init,
                                   max_evaluations=5_000_000)
        every.extend(np.hypot(*(ends - ref.end_states[:, :2]).T))
    every = np.array(every)
    print(f"checked all {every.size}: max error {1e3 * every.max():.3f} mm, 99th pct "
          f"{1e3 * np.percentile(every, 99):.3f} mm, over 1 mm: {int((every > 1e-3).sum())}")
