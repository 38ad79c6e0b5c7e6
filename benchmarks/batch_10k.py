"""10,000 × 5 s `slip` runs with random inputs, timed on all cores, every run checked against
a tight reference, over one or more seeds (issue 10; issue 25: "a batch survives its worst
run").

Per seed: five groups of 2000 runs, each group on its own random slope (0–15°) and heading,
each run its own random constant side torques in ±8 N·m, the compiled batch with the
Rosenbrock method (ROS34PW2) at the given tolerances: that batch is timed (wall, and the
process CPU time, which moves less with a shared machine's load). Then every one of the
10,000 runs is checked against the same compiled batch at ``--ref-rtol`` (atol a hundredth
of it), the end-position error in m. The reference's own error is checked where it would
change the verdict first: the 20 runs of the seed with the largest error are run again at a
hundredth of ``--ref-rtol`` and the largest change of their reference end position is
printed (``ref err``); "within 1 mm" counts a run's error plus that. A run that stalls or
fails is marked by the batch (``BatchResult.status``), the others are returned: the
benchmark names each one with its inputs. Usage::

    PYTHONPATH=src python benchmarks/batch_10k.py 9e-6 1e-9              # rtol atol, seed 7
    PYTHONPATH=src python benchmarks/batch_10k.py 9e-6 1e-9 --seeds 10   # seeds 7..16
    PYTHONPATH=src python benchmarks/batch_10k.py 9e-6 1e-9 --ref-rtol 1e-10  # the old reference
    PYTHONPATH=src python benchmarks/batch_10k.py 9e-6 1e-9 --runs 50    # a quick check
    PYTHONPATH=src python benchmarks/batch_10k.py 9e-6 1e-9 --seeds 10 --plot batch_errors.png

Prints per seed: the wall time of the 10,000 runs (batches only, after a warm-up compile),
their process CPU time (total and per core), the runs returned, stalled or failed (named),
the worst and 99th-percentile error over all 10,000, the runs over 1 mm, the largest
evaluation count, the reference's cost and its own error; then a summary over the seeds and
the peak resident memory. Progress with the time left on stderr (:mod:`skidsteer.progress`).

The reference at rtol 1e-8 (default) against 1e-10, measured on all 10,000 runs of seed 7
(2026-12-24): end positions within 0.0066 mm of each other (99th percentile 0.00012 mm, the
largest also found by the 20-run check), at 54.5 s of CPU against 231 s (the timed batch at
9e-6: 12.2 s).
"""
import argparse
import os
import resource
import time

import numpy as np

import skidsteer as ss
from skidsteer import batch
from skidsteer.progress import Steps

GROUPS, WORST = 5, 20
REF_COST = 4  # a reference run costs about 4 timed runs (seeds 7, 8: 52.0 / 12.2, 44.2 / 9.7 s
#              of CPU), for the time left

ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
ap.add_argument("rtol", type=float)
ap.add_argument("atol", type=float)
ap.add_argument("--seeds", type=int, default=1, help="seeds 7, 8, ... (default 1: seed 7)")
ap.add_argument("--runs", type=int, default=2000,
                help="runs a group (default 2000; fewer: a quick check, another draw)")
ap.add_argument("--plot", metavar="FILE",
                help="also write each seed's error distribution (fraction of runs over an error)")
ap.add_argument("--ref-rtol", type=float, default=1e-8,
                help="the reference batch's rtol (atol a hundredth of it; default 1e-8)")
args = ap.parse_args()
RT, AT, REF, RUNS = args.rtol, args.atol, args.ref_rtol, args.runs
cores = len(os.sched_getaffinity(0))
v = ss.pioneer3at()


def run(sched, terr, init, rtol, atol, **kw):
    return batch.simulate_batch(v, inputs=sched, duration=5.0, model="slip", method="ROS",
                                rtol=rtol, atol=atol, terrain=terr, initial=init, **kw)


def draw(seed):
    """The seed's five groups: (slope_deg, heading_rad, torques (RUNS, 2) N·m)."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(GROUPS):
        slope, head = float(rng.uniform(0, 15)), float(rng.uniform(-np.pi, np.pi))
        out.append((slope, head, rng.uniform(-8, 8, (RUNS, 2))))
        rng.choice(RUNS, 20, replace=False)  # the former 20-run sample's draw: the same inputs
    return out


def named(seed, g, i, slope, head, tq):
    return (f"seed {seed} group {g} run {i} ({slope!r} deg, heading {head!r} rad, torques "
            f"{float(tq[i, 0])!r} / {float(tq[i, 1])!r} N m)")


batch.simulate_batch(v, inputs=[ss.ConstantTorque(1.0, 2.0)] * 2, duration=0.5, model="slip",
                     method="ROS", rtol=RT, atol=AT)  # compile or load the cache
seeds = range(7, 7 + args.seeds)
units = len(seeds) * GROUPS * RUNS * (1 + REF_COST)
rows, curves = [], []
with Steps("batch runs") as steps:
    done = 0
    for seed in seeds:
        wall = cpu = ref_wall = ref_cpu = 0.0
        not_ok, worst_evals, errs, ref_bad = [], 0, [], []
        groups = draw(seed)
        cases = []
        for g, (slope, head, tq) in enumerate(groups):
            sched = [ss.ConstantTorque(float(a), float(b)) for a, b in tq]
            cases.append((sched, ss.Plane.from_degrees(slope), ss.InitialState(heading=head)))
            steps(done, units, f"seed {seed} group {g} timed")
            t, c = time.perf_counter(), time.process_time()
            r = run(*cases[-1], RT, AT)
            wall += time.perf_counter() - t
            cpu += time.process_time() - c
            done += RUNS
            worst_evals = max(worst_evals, int(r.evaluations.max()))
            not_ok += [f"{named(seed, g, i, slope, head, tq)}: {r.status[i]}, {r.reasons[i]}"
                       for i in r.failed]
            cases[-1] += (r.end_states[:, :2].copy(), len(r.status))
        returned = sum(c[4] for c in cases)
        refs = []
        for g, (sched, terr, init, ends, _) in enumerate(cases):
            base = done

            def show(k, total, base=base, what=f"seed {seed} group {g} reference"):
                steps(base + REF_COST * k, units, what)

            t, c = time.perf_counter(), time.process_time()
            ref = run(sched, terr, init, REF, REF / 100, max_evaluations=5_000_000,
                      progress=show)
            ref_wall += time.perf_counter() - t
            ref_cpu += time.process_time() - c
            done += REF_COST * RUNS
            slope, head, tq = groups[g]
            ref_bad += [f"{named(seed, g, i, slope, head, tq)}: {ref.status[i]}, "
                        f"{ref.reasons[i]}" for i in ref.failed]
            refs.append(ref.end_states[:, :2])
            errs.append(np.hypot(*(ends - refs[-1]).T))
        steps(done, units, f"seed {seed} reference check")
        errs = np.concatenate(errs)  # NaN where the run or its reference did not finish
        worst = np.argsort(np.where(np.isnan(errs), -1.0, errs))[::-1][:WORST]
        ref_err = 0.0
        t, c = time.perf_counter(), time.process_time()
        for g in range(GROUPS):
            idx = [int(k) % RUNS for k in worst if k // RUNS == g]
            if idx:
                sched, terr, init = cases[g][:3]
                tight = run([sched[i] for i in idx], terr, init, REF / 100, REF / 1e4,
                            max_evaluations=20_000_000)
                slope, head, tq = groups[g]
                ref_bad += [f"{named(seed, g, idx[i], slope, head, tq)}: its check at rtol "
                            f"{REF / 100:g} {tight.status[i]}, {tight.reasons[i]}"
                            for i in tight.failed]
                ref_err = max(ref_err, float(np.nanmax(np.hypot(
                    *(tight.end_states[:, :2] - refs[g][idx]).T))))
        check_wall, check_cpu = time.perf_counter() - t, time.process_time() - c
        checked = int(np.isfinite(errs).sum())
        top = int(worst[0])
        slope, head, tq = groups[top // RUNS]
        curves.append((seed, np.sort(errs[np.isfinite(errs)]) + ref_err))
        rows.append((seed, wall, cpu, returned, len(not_ok), np.nanmax(errs) + ref_err,
                     checked))
        print(f"seed {seed}: {GROUPS * RUNS:,} slip runs {wall:.2f} s wall, {cpu:.2f} s CPU "
              f"({cpu / cores:.2f} s a core); returned {returned}, stalled or failed "
              f"{len(not_ok)}; checked {checked} of {GROUPS * RUNS:,}: max error {1e3 * np.nanmax(errs):.3f} "
              f"mm, 99th pct {1e3 * np.nanpercentile(errs, 99):.3f} mm, over 1 mm "
              f"{int((errs + ref_err > 1e-3).sum())}; most evaluations {worst_evals}; "
              f"reference rtol {REF:g}: {ref_wall:.1f} s wall, {ref_cpu:.1f} s CPU, ref err "
              f"{1e3 * ref_err:.5f} mm (its {WORST} worst runs at rtol {REF / 100:g}: "
              f"{check_wall:.1f} s wall, {check_cpu:.1f} s CPU)",
              flush=True)
        print(f"    worst: {named(seed, top // RUNS, top % RUNS, slope, head, tq)}")
        for line in not_ok:
            print("    not ok:", line)
        for line in ref_bad:
            print("    reference not ok:", line)
    steps(units, units, "done")
if len(rows) > 1:
    a = np.array([r[1:] for r in rows], dtype=float)
    print(f"{len(rows)} seeds: wall {a[:, 0].min():.2f}-{a[:, 0].max():.2f} s (median "
          f"{np.median(a[:, 0]):.2f}), CPU {a[:, 1].min():.2f}-{a[:, 1].max():.2f} s "
          f"({a[:, 1].min() / cores:.2f}-{a[:, 1].max() / cores:.2f} s a core); every seed "
          f"returned all runs: {bool((a[:, 2] == GROUPS * RUNS).all())}; stalled or failed "
          f"{int(a[:, 3].sum())}; every run checked: "
          f"{bool((a[:, 5] == GROUPS * RUNS).all())}; worst error (with ref err) "
          f"{1e3 * a[:, 4].max():.3f} mm; seeds under 10 s wall: {int((a[:, 0] < 10).sum())}, "
          f"every run within 1 mm: {int(((a[:, 4] < 1e-3) & (a[:, 5] == GROUPS * RUNS)).sum())}")
if args.plot:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from skidsteer.vehicle import atomic_output

    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    for seed, e in curves:
        ax.loglog(1e3 * e, 1.0 - np.arange(e.size) / e.size, lw=1, label=f"seed {seed}")
    ax.axvline(1.0, color="k", ls="--", lw=1, label="1 mm")
    ax.set_xlabel("end-position error against the reference (+ its own error), mm")
    ax.set_ylabel("fraction of runs with at least this error")
    ax.set_title(f"{GROUPS * RUNS:,} slip runs a seed, ROS rtol {RT:g}, atol {AT:g}",
                 fontsize=10)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    fig.tight_layout()
    with atomic_output(args.plot, suffix=os.path.splitext(args.plot)[1]) as tmp:
        fig.savefig(tmp, dpi=120)
    print("wrote", args.plot)
print("peak RSS MiB", resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024)
