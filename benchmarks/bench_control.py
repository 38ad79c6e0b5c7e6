"""Controllers × MPC internal models on the slip model: Pioneer 3-AT flat and on 10°, Husky
A200 flat.

Each row is one :func:`skidsteer.control.track.track` run: Gerono lemniscate (A = 2 m),
asked 0.5 m/s, 10 Hz controller, the slip model under its PI wheel loop on the compiled
backend (and Kanayama on the MuJoCo multibody model with the slip model's drive laws),
two laps' time (steady state: everything after the first lap), slope uphill
across the figure-eight (azimuth 90°). The profile runs the asked speed wherever the motor
can hold it and slows the turns to the steady turns it can hold
(:mod:`skidsteer.control.limits`). MPC: 2 s horizon (N = 20), SQP (qrqp) on the generated C;
solve time per step is the process's CPU time (one core; OMP_NUM_THREADS=1). Usage::

    OMP_NUM_THREADS=1 PYTHONPATH=src python benchmarks/bench_control.py [out.json] [--plots DIR]
        [--imposed | --mismatch | --speed | --gym] [--no-feedforward] [--only ROWS]

``--mismatch``: the plant's friction coefficients 30 % above the controller's model, P3-AT
flat, every controller on the clock and re-timed (path following).

Prints a Markdown table (the one in docs/control.md) and writes the figures as JSON.
``--imposed`` instead imposes the commanded rim speeds (``wheel_mode="speed"``, the thesis's
ADAMS drive: no motor limit), where the requested 0.5 m/s is drivable, for the kinematic laws,
Caracciolo and the constant-ICR and dynamic (imposed-rim internal model) MPCs.

``--only caracciolo,mpc/dynamic``: only those rows (controller, or controller/internal
model). ``--no-feedforward``: the kinematic laws without the steady-turn feed-forward
(:func:`skidsteer.control.limits.steady_feedforward`; the unicycle's view and the χ
mapping, as issue 12's loop ran them).

``--speed`` instead measures the MPC's solve time (CasADi's virtual machine against the
generated, compiled C; IPOPT against SQP with qrqp; every internal model) on the same 100
warm-started calls along a lemniscate (A = 2 m, 0.3 m/s, the robot 2 cm off the reference;
10 Hz, N = 20), as CPU time per call (``time.process_time``; median and p95), and the
default Gymnasium environment's steps per second (2,000 uniform random actions with resets,
CPU time) and, in the same run, the single, synchronous-vector and thread-vector
environments' steps per wall-clock second side by side (4 copies; ``--gym`` runs only
this part)::

    OMP_NUM_THREADS=1 PYTHONPATH=src python benchmarks/bench_control.py out.json --speed
"""
import json
import os
import sys
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np

from skidsteer.control.mpc import MPC
from skidsteer.control.observe import Observation
from skidsteer.control.paths import lemniscate, time_parametrise
from skidsteer.control.plot import tracking
from skidsteer.control.track import track
from skidsteer.vehicle import pioneer3at, preset

V = pioneer3at()
REF = time_parametrise(lemniscate(2.0), V, 0.3, 30.0)
R = V.geometry.wheel_radius


def speed_tables():
    """MPC solve times and Gymnasium steps/s (``--speed``; module docstring). The CasADi VM
    and the generated C of one (model, solver) are called alternately, call by call, on the
    same observations (each its own warm start), so that a changing load on a shared machine
    falls on both alike."""

    def mpc_times(model, solver, calls=100):
        ms = {cg: MPC(V, internal_model=model, chi=1.57, nlp_solver=solver, codegen=cg)
              for cg in (False, True)}
        ts = {False: [], True: []}
        for k in range(calls):
            r = REF.at(1.0 + 0.1 * k)
            obs = Observation(t=1.0 + 0.1 * k, x=r.x + 0.02, y=r.y, yaw=r.yaw, vx=r.v, vy=0.0,
                              wz=r.w, omega_left=r.v / R, omega_right=r.v / R)
            for cg, m in ms.items():
                c = time.process_time()
                m(obs, REF)
                ts[cg].append(time.process_time() - c)
        out = {}
        for cg, m in ms.items():
            t = 1e3 * np.array(ts[cg])
            out[cg] = {"median_ms": float(np.median(t)), "p95_ms": float(np.percentile(t, 95)),
                       "failed": len(m.failures), "rescued": m.rescued, "calls": calls}
        return out

    speed = {"mpc": {}, "gym": {}, "load_average_before": os.getloadavg()}
    print("| internal model | NLP solver | code | median (ms CPU) | p95 (ms CPU) | failed |")
    print("|---|---|---|---|---|---|")
    for model in ("unicycle", "icr", "dynamic"):
        for solver in ("ipopt", "sqpmethod"):
            for codegen, r in mpc_times(model, solver).items():
                key = f"{model}/{solver}/{'C' if codegen else 'python'}"
                speed["mpc"][key] = r
                print(f"| {model} | {solver} | {'generated C' if codegen else 'CasADi VM'} | "
                      f"{r['median_ms']:.2f} | {r['p95_ms']:.2f} | {r['failed']} |", flush=True)
    print(f"(load average {os.getloadavg()[0]:.1f})")

    speed["gym"] = gym_speed()
    return speed


def gym_speed(n=2000, num_envs=4):
    """Steps per second of the default environment (CPU time, one core) and, in the same
    run, environment steps per wall-clock second of the single environment, the synchronous
    vector of ``num_envs`` copies and the thread-pool one (:class:`ThreadVectorEnv`, one
    worker per core this process may use), each under the same uniform random actions."""
    import gymnasium as gym

    import skidsteer  # noqa: F401

    out = {}
    env = gym.make("skidsteer/SkidSteer-v0")
    env.reset(seed=0)
    env.step(env.action_space.sample())  # compile / warm up
    rng = np.random.default_rng(0)
    c, w = time.process_time(), time.perf_counter()
    for _ in range(n):
        _, _, term, trunc, _ = env.step(rng.uniform(-1, 1, 2).astype(np.float32))
        if term or trunc:
            env.reset()
    cpu, wall = time.process_time() - c, time.perf_counter() - w
    out["single"] = {"steps": n, "cpu_s": cpu, "wall_s": wall, "steps_per_cpu_s": n / cpu,
                     "steps_per_wall_s": n / wall, "backend": env.unwrapped.plant.backend}
    print(f"\nGymnasium skidsteer/SkidSteer-v0 ({out['single']['backend']}): "
          f"{n / cpu:.0f} steps/s (CPU, one core)")
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    print("\n| environment | copies | workers | env steps / s (wall) | ratio to single |")
    print("|---|---|---|---|---|")
    print(f"| single | 1 | 1 | {n / wall:.0f} | 1.00 |")
    for mode in ("sync", "vector_entry_point"):
        vec = gym.make_vec("skidsteer/SkidSteer-v0", num_envs=num_envs, vectorization_mode=mode)
        vec.reset(seed=0)
        vec.step(vec.action_space.sample())
        steps = max(n // num_envs, 1)
        w = time.perf_counter()
        for _ in range(steps):
            vec.step(rng.uniform(-1, 1, (num_envs, 2)).astype(np.float32))
        wall_v = time.perf_counter() - w
        vec.close()
        rate = steps * num_envs / wall_v
        name = "SyncVectorEnv" if mode == "sync" else "ThreadVectorEnv"
        out[name] = {"copies": num_envs, "workers": 1 if mode == "sync" else cores,
                     "env_steps": steps * num_envs, "wall_s": wall_v, "steps_per_wall_s": rate,
                     "ratio_to_single": rate / out["single"]["steps_per_wall_s"]}
        print(f"| {name} | {num_envs} | {out[name]['workers']} | {rate:.0f} | "
              f"{out[name]['ratio_to_single']:.2f} |", flush=True)
    out["load_average"] = os.getloadavg()
    print(f"(load average {out['load_average'][0]:.1f} over {cores} cores)")
    return out


if "--speed" in sys.argv or "--gym" in sys.argv:
    res = speed_tables() if "--speed" in sys.argv else {"gym": gym_speed()}
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    if args:
        with open(args[0], "w") as f:
            json.dump(res, f, indent=2)
    sys.exit(0)

ROWS = [("pure-pursuit", None, "compiled"), ("kanayama", None, "compiled"),
        ("kozlowski", None, "compiled"), ("caracciolo", None, "compiled"),
        ("mpc", "unicycle", "compiled"), ("mpc", "icr", "compiled"),
        ("mpc", "dynamic", "compiled"), ("kanayama", None, "mujoco")]
imposed = "--imposed" in sys.argv
mismatch = "--mismatch" in sys.argv
if imposed:
    ROWS = [("pure-pursuit", None, "compiled"), ("kanayama", None, "compiled"),
            ("kozlowski", None, "compiled"), ("caracciolo", None, "compiled"),
            ("mpc", "icr", "compiled"), ("mpc", "dynamic", "compiled")]
# (vehicle, slope, friction factor of the plant, retime)
CASES = [("pioneer3at", 0.0, 1.0, False), ("pioneer3at", 10.0, 1.0, False),
         ("husky_a200", 0.0, 1.0, False)]
if imposed:
    CASES = CASES[:2]
if mismatch:
    ROWS = [r for r in ROWS if r[2] == "compiled" and r[1] != "unicycle"]
    CASES = [("pioneer3at", 0.0, 1.3, True), ("pioneer3at", 0.0, 1.3, False)]  # re-timed first
if "--only" in sys.argv:  # e.g. --only caracciolo,mpc/dynamic
    only = sys.argv[sys.argv.index("--only") + 1].split(",")
    ROWS = [r for r in ROWS if r[0] in only or f"{r[0]}/{r[1]}" in only]
args = [a for a in sys.argv[1:] if not a.startswith("--")]
plots = sys.argv[sys.argv.index("--plots") + 1] if "--plots" in sys.argv else None
if plots:
    args = [a for a in args if a != plots]
    os.makedirs(plots, exist_ok=True)
if "--only" in sys.argv:
    args = [a for a in args if a != sys.argv[sys.argv.index("--only") + 1]]
out = {}
lines = [("| vehicle | controller | internal model | backend | slope | plant µ | timing | "
          "feed-forward | "
          "steady RMS (cm) | max (cm) | RMS heading (°) | mean speed (m/s) | "
          "MPC solve median / p95 (ms CPU) | failed solves | infeasible stretches | run (s) |"),
         "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
for veh, slope, mu, retime in CASES:
    for ctl, im, backend in ROWS:
        t0 = time.perf_counter()
        res = track("lemniscate", ctl, internal_model=im, model="slip", slope_deg=slope,
                    speed=0.5, backend=backend, wheel_mode="speed" if imposed else "pid",
                    vehicle=preset(veh), mismatch=mu, retime=retime,
                    feedforward="--no-feedforward" not in sys.argv)
        m = res.metrics()
        wall = time.perf_counter() - t0
        key = (f"{veh}/{ctl}{'/' + im if im else ''}{'/mujoco' if backend == 'mujoco' else ''}"
               f"@{slope:g}deg/mu{mu:g}{'/retimed' if retime else ''}")
        out[key] = {**m, "run_wall_s": wall, "duration_s": float(res.t[-1])}
        st = m.get("solve_time_ms")
        solve = f"{st['median']:.1f} / {st['p95']:.1f}" if st else "–"
        segs = m["infeasible_segments"]
        kinds = ", ".join(f"{sum(s['kind'] == k for s in segs)} {k}"
                          for k in ("profile", "run", "retimed")
                          if any(s["kind"] == k for s in segs)) or "none"
        lines.append(f"| {veh} | {ctl} | {im or '–'} | {backend} | {slope:g}° | ×{mu:g} | "
                     f"{'re-timed' if retime else 'clock'} | "
                     f"{res.settings.get('feedforward') or '–'} | "
                     f"{100 * m['rms_position_error_m']:.2f} | "
                     f"{100 * m['max_position_error_m']:.2f} | "
                     f"{m['rms_heading_error_rad'] * 57.29578:.2f} | "
                     f"{m['mean_speed_m_s']:.3f} | {solve} | "
                     f"{m.get('failed_solves', '–')} | {kinds} | {wall:.0f} |")
        print(lines[-1], flush=True)
        if "retime_delay_s" in m:
            print(f"  behind schedule at the end: {m['retime_delay_s']:.1f} s", flush=True)
        if args:  # after every row (a long run stopped early keeps what it measured)
            with open(args[0] + ".tmp", "w") as f:
                json.dump(out, f, indent=2)
            os.replace(args[0] + ".tmp", args[0])
        if plots:
            tracking(res, os.path.join(plots, key.replace("/", "-") + ".png"))
print()
print("\n".join(lines))
