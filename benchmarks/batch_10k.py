"""10,000 × 5 s `slip` runs with random inputs, timed on all cores, every run checked against
a tight reference, over one or more seeds (issue 10; issue 25: "a batch survives its worst
run").

Per seed: five groups of 2000 runs, each group on its own random slope (0–15°) and heading,
each run its own random constant side torques in ±8 N·m, the compiled batch with the
Rosenbrock method (ROS34PW2) at the given tolerances: that batch is timed (wall, and the
process CPU time, which moves less with a shared machine's load). Then every one of the
10,000 runs is checked against the same compiled batch at ``--ref-rtol`` (atol a hundredth
of it), the end-position error in m. The reference's own error is checked where it would
change the verdict first: the 20 runs of the seed with the largest error (with
``--against``, those of either setting) are run again at a hundredth of ``--ref-rtol`` and
the largest change of their reference end position is printed (``ref err``); "within 1 mm" counts a run's error plus that. A run that stalls or
fails is marked by the batch (``BatchResult.status``), the others are returned: the
benchmark names each one with its inputs. ``--against RTOL:ATOL`` also times and checks the
same runs at a second setting, alternating with the first group by group, against the same
reference (a CPU ratio measured side by side). The settings of the 1 mm bound are rtol =
atol = 2e-7 (docs/performance.md: the error scale ``2e-7 (1 + |y|)``; at the former 9e-6,
1e-9, 8 of 100,000 runs were over 1 mm). Usage::

    PYTHONPATH=src python benchmarks/batch_10k.py 2e-7 2e-7              # rtol atol, seed 7
    PYTHONPATH=src python benchmarks/batch_10k.py 2e-7 2e-7 --seeds 10   # seeds 7..16
    PYTHONPATH=src python benchmarks/batch_10k.py 2e-7 2e-7 --seeds 10 --against 9e-6:1e-9
    PYTHONPATH=src python benchmarks/batch_10k.py 2e-7 2e-7 --ref-rtol 1e-10  # the old reference
    PYTHONPATH=src python benchmarks/batch_10k.py 2e-7 2e-7 --runs 50    # a quick check
    PYTHONPATH=src python benchmarks/batch_10k.py 2e-7 2e-7 --seeds 10 --plot batch_errors.png

Prints per seed: the wall time of the 10,000 runs (batches only, after a warm-up compile),
their process CPU time (total and per core), the runs returned, stalled or failed (named),
the worst and 99th-percentile error over all 10,000, the runs over 1 mm, the mean and largest
evaluation count (each for both settings with ``--against``), the reference's cost and its
own error; then a summary over the seeds and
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
ap.add_argument("--against", metavar="RTOL:ATOL",
                help="also time and check the same runs at these tolerances (say, a former "
                     "setting), group by group beside the timed ones, against the same reference")
args = ap.parse_args()
RT, AT, REF, RUNS = args.rtol, args.atol, args.ref_rtol, args.runs
AGAINST = None
if args.against:
    try:
        AGAINST = tuple(float(x) for x in args.against.split(":"))
    except ValueError:
        AGAINST = ()
    if len(AGAINST) != 2 or not min(AGAINST) > 0:
        ap.error(f"--against {args.against!r}: must be RTOL:ATOL, two positive numbers")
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
        rng.choice(RUNS, min(20, RUNS), replace=False)  # the former sample's draw: same inputs
    return out


def named(seed, g, i, slope, head, tq):
    return (f"seed {seed} group {g} run {i} ({slope!r} deg, heading {head!r} rad, torques "
            f"{float(tq[i, 0])!r} / {float(tq[i, 1])!r} N m)")


batch.simulate_batch(v, inputs=[ss.ConstantTorque(1.0, 2.0)] * 2, duration=0.5, model="slip",
                     method="ROS", rtol=RT, atol=AT)  # compile or load the cache
settings = [(RT, AT)] + ([AGAINST] if AGAINST else [])
seeds = range(7, 7 + args.seeds)
units = len(seeds) * GROUPS * RUNS * (len(settings) + REF_COST)
rows, curves = [], []


def new_tally():
    return {"wall": 0.0, "cpu": 0.0, "not_ok": [], "worst_evals": 0, "evals": [], "ends": [],
            "returned": 0}


with Steps("batch runs") as steps:
    done = 0
    for seed in seeds:
        ref_wall = ref_cpu = 0.0
        ref_bad = []
        tallies = [new_tally() for _ in settings]
        groups = draw(seed)
        cases = []
        for g, (slope, head, tq) in enumerate(groups):
            sched = [ss.ConstantTorque(float(a), float(b)) for a, b in tq]
            cases.append((sched, ss.Plane.from_degrees(slope), ss.InitialState(heading=head)))
            # with --against, the two settings alternate which runs first, group by group, so
            # that a change of the machine's load falls on both alike
            order = range(len(settings)) if g % 2 == 0 else reversed(range(len(settings)))
            for k in order:
                rt, at = settings[k]
                tl = tallies[k]
                steps(done, units, f"seed {seed} group {g} timed rtol {rt:g}")
                t, c = time.perf_counter(), time.process_time()
                r = run(*cases[-1], rt, at)
                tl["wall"] += time.perf_counter() - t
                tl["cpu"] += time.process_time() - c
                done += RUNS
                tl["worst_evals"] = max(tl["worst_evals"], int(r.evaluations.max()))
                tl["evals"].append(r.evaluations)
                tl["not_ok"] += [f"{named(seed, g, i, slope, head, tq)}: {r.status[i]}, "
                                 f"{r.reasons[i]}" for i in r.failed]
                tl["ends"].append(r.end_states[:, :2].copy())
                tl["returned"] += len(r.status)
        refs = []
        for g, (sched, terr, init) in enumerate(cases):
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
        steps(done, units, f"seed {seed} reference check")
        for tl in tallies:  # NaN where the run or its reference did not finish
            tl["errs"] = np.concatenate([np.hypot(*(e - rf).T) for e, rf in zip(tl["ends"], refs)])
            tl["worst"] = np.argsort(np.where(np.isnan(tl["errs"]), -1.0, tl["errs"]))[::-1][:WORST]
        check = sorted({int(k) for tl in tallies for k in tl["worst"]})
        ref_err = 0.0
        t, c = time.perf_counter(), time.process_time()
        for g in range(GROUPS):
            idx = [k % RUNS for k in check if k // RUNS == g]
            if idx:
                sched, terr, init = cases[g]
                tight = run([sched[i] for i in idx], terr, init, REF / 100, REF / 1e4,
                            max_evaluations=20_000_000)
                slope, head, tq = groups[g]
                ref_bad += [f"{named(seed, g, idx[i], slope, head, tq)}: its check at rtol "
                            f"{REF / 100:g} {tight.status[i]}, {tight.reasons[i]}"
                            for i in tight.failed]
                ref_err = max(ref_err, float(np.nanmax(np.hypot(
                    *(tight.end_states[:, :2] - refs[g][idx]).T))))
        check_wall, check_cpu = time.perf_counter() - t, time.process_time() - c
        row = [seed]
        for k, ((rt, at), tl) in enumerate(zip(settings, tallies)):
            errs, wall, cpu = tl["errs"], tl["wall"], tl["cpu"]
            checked = int(np.isfinite(errs).sum())
            top = int(tl["worst"][0])
            slope, head, tq = groups[top // RUNS]
            if k == 0:
                curves.append((seed, np.sort(errs[np.isfinite(errs)]) + ref_err))
            row.append((wall, cpu, tl["returned"], len(tl["not_ok"]), np.nanmax(errs) + ref_err,
                        checked))
            evals = np.concatenate(tl["evals"])
            print(f"{'seed ' + str(seed) if k == 0 else '    against'} rtol {rt:g} atol {at:g}: "
                  f"{GROUPS * RUNS:,} slip runs {wall:.2f} s wall, {cpu:.2f} s CPU "
                  f"({cpu / cores:.2f} s a core); returned {tl['returned']}, stalled or failed "
                  f"{len(tl['not_ok'])}; checked {checked} of {GROUPS * RUNS:,}: max error "
                  f"{1e3 * np.nanmax(errs):.3f} mm, 99th pct {1e3 * np.nanpercentile(errs, 99):.3f} "
                  f"mm, over 1 mm {int((errs + ref_err > 1e-3).sum())}; evaluations a run "
                  f"{evals.mean():.0f} (mean), {tl['worst_evals']} (most)", flush=True)
            print(f"    worst: {named(seed, top // RUNS, top % RUNS, slope, head, tq)}")
            for line in tl["not_ok"]:
                print("    not ok:", line)
        print(f"    reference rtol {REF:g}: {ref_wall:.1f} s wall, {ref_cpu:.1f} s CPU, ref err "
              f"{1e3 * ref_err:.5f} mm (the {len(check)} worst runs at rtol {REF / 100:g}: "
              f"{check_wall:.1f} s wall, {check_cpu:.1f} s CPU)", flush=True)
        if AGAINST:
            print(f"    CPU ratio rtol {RT:g} / rtol {AGAINST[0]:g}: "
                  f"{tallies[0]['cpu'] / tallies[1]['cpu']:.3f}")
        for line in ref_bad:
            print("    reference not ok:", line)
        rows.append(row)
    steps(units, units, "done")
if len(rows) > 1:
    for k, (rt, at) in enumerate(settings):
        a = np.array([r[1 + k] for r in rows], dtype=float)
        print(f"rtol {rt:g} atol {at:g}, {len(rows)} seeds: wall {a[:, 0].min():.2f}-"
              f"{a[:, 0].max():.2f} s (median {np.median(a[:, 0]):.2f}), CPU "
              f"{a[:, 1].min():.2f}-{a[:, 1].max():.2f} s ({a[:, 1].min() / cores:.2f}-"
              f"{a[:, 1].max() / cores:.2f} s a core); every seed returned all runs: "
              f"{bool((a[:, 2] == GROUPS * RUNS).all())}; stalled or failed "
              f"{int(a[:, 3].sum())}; every run checked: "
              f"{bool((a[:, 5] == GROUPS * RUNS).all())}; worst error (with ref err) "
              f"{1e3 * a[:, 4].max():.3f} mm; seeds under 10 s wall: {int((a[:, 0] < 10).sum())}, "
              f"every run within 1 mm: "
              f"{int(((a[:, 4] < 1e-3) & (a[:, 5] == GROUPS * RUNS)).sum())}")
    if AGAINST:
        c = np.array([[r[1][1], r[2][1]] for r in rows])
        print(f"CPU ratio rtol {RT:g} / rtol {AGAINST[0]:g}: per seed {(c[:, 0] / c[:, 1]).min():.3f}-"
              f"{(c[:, 0] / c[:, 1]).max():.3f}, all seeds {c[:, 0].sum() / c[:, 1].sum():.3f}")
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
