"""Stalls over random ordinary inputs: every model × input mode, 1,000 runs each (issue 25).

For ``coulomb`` and ``slip`` and each input mode (torque, hold, speed, pid), 1,000 random
3 s runs of the Pioneer 3-AT on the compiled backend, each under its single run's default
method (``Model.method_for`` of its schedule, :func:`skidsteer.backends.compiled_method`) and
default tolerances, in four equal kinds:

* ``breakaway``: from rest on the flat, side commands of log-uniform size with random signs
  (torques 0.05–8 N·m, across the rolling threshold ``fr N_side r`` ≈ 0.8 N·m and the spin
  breakaway; rim speeds 0.1 mm/s–1 m/s); held wheels on a slope of 0–1.5× the friction angle;
* ``coast``: from a random motion (|vx| ≤ 1.5 m/s, |vy| ≤ 0.3 m/s, |wz| ≤ 2 rad/s) with
  the drive off (torque 0, wheels held, rim speed 0);
* ``slow-spin``: spins in place, opposite commands of 0.5–5 mm/s (speeds) or 0.05–3 N·m
  (torques), from rest or from the spin's own speed;
* ``nearly-stuck``: on a slope within 2° below the friction angle ``atan µ``, random heading,
  from rest, commands as ``breakaway``.

A group of 50 runs shares a slope, heading and initial state (drawn per group); every run
has its own commands. The evaluation budget is the default cap of a 3 s run
(:func:`skidsteer.backends.evaluation_cap`: 100,000): a run that reaches it is a stall.
Prints per model × mode the evaluation distribution (median, 99th percentile, max) and the
stalls and failures with their inputs. Usage::

    PYTHONPATH=src python benchmarks/bench_stalls.py            # 1,000 a model x mode
    PYTHONPATH=src python benchmarks/bench_stalls.py --quick    # 100 a model x mode
    PYTHONPATH=src python benchmarks/bench_stalls.py --only coulomb/pid  # one cell, same draw
    PYTHONPATH=src python benchmarks/bench_stalls.py --method RK45  # one method for every run
"""
from __future__ import annotations

import argparse
import math
import time

import numpy as np

import skidsteer as ss
from skidsteer import batch
from skidsteer import models as _models
from skidsteer.backends import compiled_method, evaluation_cap

KINDS = ("breakaway", "coast", "slow-spin", "nearly-stuck")
MODES = ("torque", "hold", "speed", "pid")
GROUP = 50
DURATION = 3.0


def commands(rng, mode, kind, n):
    """(n, 2) side commands of ``mode`` for ``kind`` (N·m or m/s)."""
    if kind == "coast":
        return np.zeros((n, 2))
    if kind == "slow-spin":
        lo, hi = (0.05, 3.0) if mode == "torque" else (5e-4, 5e-3)
        s = np.exp(rng.uniform(math.log(lo), math.log(hi), n)) * rng.choice([-1, 1], n)
        return np.column_stack([-s, s])
    lo, hi = (0.05, 8.0) if mode == "torque" else (1e-4, 1.0)
    mag = np.exp(rng.uniform(math.log(lo), math.log(hi), (n, 2)))
    return mag * rng.choice([-1, 1], (n, 2))


def schedule(mode, left, right):
    if mode == "torque":
        return ss.ConstantTorque(float(left), float(right))
    if mode == "hold":
        return ss.Hold()
    cls = ss.PrescribedSpeed if mode == "speed" else ss.SpeedCommand
    return cls((0.0,), (float(left),), (float(right),))


def group(rng, v, model, mode, kind, n, run=True, method=None):
    """Draw one group's inputs from ``rng`` and, if ``run``, simulate it (the draws do not
    depend on the runs, so a cell skipped with ``run=False`` leaves the others' draws as they
    are)."""
    mu = v.tyre.friction_coefficient
    friction_deg = math.degrees(math.atan(mu))
    slope, heading, init = 0.0, float(rng.uniform(-math.pi, math.pi)), {}
    if kind == "nearly-stuck":
        slope = friction_deg - float(rng.uniform(0, 2))
    elif kind == "breakaway" and mode == "hold":
        slope = float(rng.uniform(0, 1.5 * friction_deg))
    elif kind == "coast":
        init = {"vx": float(rng.uniform(-1.5, 1.5)), "vy": float(rng.uniform(-0.3, 0.3)),
                "yaw_rate": float(rng.uniform(-2, 2))}
    cmds = commands(rng, mode, kind, n)
    scheds = [schedule(mode, a, b) for a, b in cmds]
    if kind == "slow-spin" and mode != "torque" and rng.random() < 0.5:
        # from the spin's own speed (the mean of the group's commands), not from rest
        wz = float(np.mean(cmds[:, 1])) / (v.geometry.track / 2)
        init = {"yaw_rate": wz}
    if not run:
        return [], [], []
    terrain = ss.Plane.from_degrees(slope)
    initial = ss.InitialState(heading=heading, **init)
    method = method or compiled_method(_models.get(model).method_for(mode, v, scheds[0]))
    tol = _models.get(model).tolerances
    r = batch.simulate_batch(v, inputs=scheds, duration=DURATION, model=model, method=method,
                             rtol=tol[0], atol=tol[1], terrain=terrain, initial=initial)
    bad = [f"{kind} slope {slope:.2f} deg heading {heading:.2f} rad initial {init} "
           f"commands {cmds[i, 0]:.4g} / {cmds[i, 1]:.4g} ({method}): {r.status[i]}, "
           f"{r.reasons[i]}" for i in r.failed]
    return r.evaluations, r.status, bad


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="100 runs a model x mode, not 1,000")
    ap.add_argument("--seed", type=int, default=25)
    ap.add_argument("--only", metavar="MODEL/MODE", default=None,
                    help="run only this cell, e.g. coulomb/pid (the others are drawn, not run, "
                         "so its inputs are the full run's)")
    ap.add_argument("--method", choices=("RK45", "ROS"), default=None,
                    help="every run under this compiled method instead of its default "
                         "(the same draw: the default's cost against one method's)")
    args = ap.parse_args()
    per = 100 if args.quick else 1000
    rng = np.random.default_rng(args.seed)
    v = ss.pioneer3at()
    cap = evaluation_cap(DURATION, None)
    print(f"{per} runs a model x mode ({per // 4} a kind), {DURATION:g} s each, compiled "
          f"backend, {args.method or 'default'} methods; budget {cap} evaluations a run", flush=True)
    batch.simulate_batch(v, inputs=[ss.ConstantTorque(1.0, 2.0)] * 2, duration=0.1,
                         model="slip", method="ROS")  # compile or load the cache
    combos = [(mo, md) for mo in ("coulomb", "slip") for md in MODES]
    total_stalls = total_failed = 0
    t_start = time.perf_counter()
    if args.only is not None and args.only not in {f"{mo}/{md}" for mo, md in combos}:
        ap.error(f"--only: {args.only!r} is not one of "
                 f"{', '.join(f'{mo}/{md}' for mo, md in combos)}")
    for k, (model, mode) in enumerate(combos):
        run = args.only is None or args.only == f"{model}/{mode}"
        evals, status, bad = [], [], []
        for kind in KINDS:
            left = per // 4
            while left > 0:
                n = min(GROUP, left)
                e, s, b = group(rng, v, model, mode, kind, n, run, args.method)
                evals.extend(e)
                status.extend(s)
                bad.extend(b)
                left -= n
        if not run:
            continue
        evals, status = np.array(evals), np.array(status)
        stalls, failed = int((status == "stalled").sum()), int((status == "failed").sum())
        total_stalls += stalls
        total_failed += failed
        el = time.perf_counter() - t_start
        print(f"[{k + 1}/{len(combos)}] {model:7s} {mode:6s}: evaluations median "
              f"{np.median(evals):.0f}, p99 {np.percentile(evals, 99):.0f}, max "
              f"{evals.max():.0f}; stalled {stalls}, failed {failed} (elapsed {el:.0f} s, "
              f"left ~{el / (k + 1) * (len(combos) - k - 1):.0f} s)", flush=True)
        for line in bad:
            print("    ", line)
    cells = 1 if args.only is not None else len(combos)
    print(f"all: {total_stalls} stalled, {total_failed} failed of {per * cells} runs")


if __name__ == "__main__":
    main()
