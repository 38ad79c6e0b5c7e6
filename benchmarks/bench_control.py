"""Controllers × MPC internal models × flat / 10° slope on the slip model of the Pioneer 3-AT.

Each row is one :func:`skidsteer.control.track.track` run: Gerono lemniscate (A = 2 m),
requested 0.5 m/s, 10 Hz controller, the slip model under its PI wheel loop on the compiled
backend (and Kanayama on the MuJoCo multibody model with the slip model's drive laws),
two laps' time (steady state: everything after the first lap), slope uphill
across the figure-eight (azimuth 90°). The profile's speed is capped where the motor cannot
turn faster (docs/control.md). MPC: 2 s horizon (N = 20), IPOPT; solve time per step is the
process's CPU time (one core; OMP_NUM_THREADS=1), wall time beside it. Usage::

    OMP_NUM_THREADS=1 PYTHONPATH=src python benchmarks/bench_control.py [out.json] [--plots DIR]
        [--imposed]

Prints a Markdown table (the one in docs/control.md) and writes the figures as JSON.
``--imposed`` instead imposes the commanded rim speeds (``wheel_mode="speed"``, the thesis's
ADAMS drive: no motor limit), where the requested 0.5 m/s is drivable, for the kinematic laws,
Caracciolo and the constant-ICR and dynamic (imposed-rim internal model) MPCs.
"""
import json
import os
import sys
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")

from skidsteer.control.plot import tracking
from skidsteer.control.track import track

ROWS = [("pure-pursuit", None, "compiled"), ("kanayama", None, "compiled"),
        ("kozlowski", None, "compiled"), ("caracciolo", None, "compiled"),
        ("mpc", "unicycle", "compiled"), ("mpc", "icr", "compiled"),
        ("mpc", "dynamic", "compiled"), ("kanayama", None, "mujoco")]
imposed = "--imposed" in sys.argv
if imposed:
    ROWS = [("pure-pursuit", None, "compiled"), ("kanayama", None, "compiled"),
            ("kozlowski", None, "compiled"), ("caracciolo", None, "compiled"),
            ("mpc", "icr", "compiled"), ("mpc", "dynamic", "compiled")]
args = [a for a in sys.argv[1:] if not a.startswith("--")]
plots = sys.argv[sys.argv.index("--plots") + 1] if "--plots" in sys.argv else None
if plots:
    args = [a for a in args if a != plots]
    os.makedirs(plots, exist_ok=True)
out = {}
lines = [("| controller | internal model | backend | slope | steady RMS (cm) | max (cm) | "
          "RMS heading (°) | MPC solve median / max (ms CPU) | wall median (ms) | run (s) |"),
         "|---|---|---|---|---|---|---|---|---|---|"]
for slope in (0.0, 10.0):
    for ctl, im, backend in ROWS:
        t0 = time.perf_counter()
        res = track("lemniscate", ctl, internal_model=im, model="slip", slope_deg=slope,
                    speed=0.5, backend=backend, wheel_mode="speed" if imposed else "pid")
        m = res.metrics()
        wall = time.perf_counter() - t0
        key = f"{ctl}{'/' + im if im else ''}{'/mujoco' if backend == 'mujoco' else ''}@{slope:g}deg"
        out[key] = {**m, "run_wall_s": wall, "duration_s": float(res.t[-1])}
        st = m.get("solve_time_ms")
        solve = f"{st['median']:.1f} / {st['max']:.1f}" if st else "–"
        wmed = f"{st['wall_median']:.1f}" if st else "–"
        lines.append(f"| {ctl} | {im or '–'} | {backend} | {slope:g}° | "
                     f"{100 * m['rms_position_error_m']:.2f} | "
                     f"{100 * m['max_position_error_m']:.2f} | "
                     f"{m['rms_heading_error_rad'] * 57.29578:.2f} | {solve} | {wmed} | "
                     f"{wall:.0f} |")
        print(lines[-1], flush=True)
        if plots:
            tracking(res, os.path.join(plots, key.replace("/", "-") + ".png"))
print()
print("\n".join(lines))
if args:
    with open(args[0], "w") as f:
        json.dump(out, f, indent=2)
