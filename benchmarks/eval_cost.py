"""Core time per right-hand-side evaluation of the compiled `slip` model, alone and in a ROS run.

Process CPU time (not wall time: this machine is shared, and CPU time moves far less with the
load), 5 s simulated, on a 7° plane:

* ``derivative``: the compiled model derivative called in a compiled loop at two states (a
  turn, and a spin with the left rim inside the friction band), per call;
* ``ROS run``: 20 random constant torque pairs in ±8 N·m through the compiled ROS34PW2 kernel
  at rtol 1e-5, atol 1e-9 (about the 10,000-run batch's setting, 9e-6), core time over all evaluations,
  so the integrator's own work (Jacobian, factorisation, stages) is included.

Usage::

    PYTHONPATH=src python benchmarks/eval_cost.py
"""
import time

import numpy as np

import skidsteer as ss
from skidsteer import integrate, models
from skidsteer.backends import compiled


def _loop(n, t, y, out, ctx):
    s = 0.0
    for _ in range(n):
        y[3] += 1e-12  # a new state each call: nothing to hoist
        derivative(t, y, out, ctx)  # noqa: F821 - bound by compiled.jit
        s += out[3]
    return s


def main():
    m = models.get("slip")
    v = ss.pioneer3at()
    terrain = ss.Plane.from_degrees(7.0)
    p = m.params(v, terrain)
    loop = compiled.jit(_loop, {"derivative": compiled.kernels(m).derivative},
                        name="eval_cost_loop")
    def state(*head):  # x, y, yaw, vx, vy, wz, omega_left, omega_right; the rest 0
        y = np.zeros(len(m.state_names))
        y[:len(head)] = head
        return y

    states = {"turn": (state(0, 0, 0.3, 0.4, 0.01, 0.5, 3.0, 4.5), (3.0, 5.0)),
              "spin, left rim in the band": (
                  state(0, 0, 0.3, -0.4, -0.17, -1.4, 1e-4, -6.5), (6.65, -7.25))}
    for label, (y, cmd) in states.items():
        ctx = compiled.context(ss.ConstantTorque(*cmd), p)
        out = np.empty(len(y))
        loop(10, 0.0, y.copy(), out, ctx)
        n = 2_000_000
        t0 = time.process_time()
        loop(n, 0.0, y.copy(), out, ctx)
        print(f"derivative ({label}): {(time.process_time() - t0) / n * 1e9:.0f} ns per call")
    rng = np.random.default_rng(3)
    x0 = m.initial_state(ss.InitialState(), terrain, v)
    edges, ts = np.array([0.0, 5.0]), np.linspace(0.0, 5.0, 11)
    out = np.empty((len(ts), len(x0)))
    runs = [compiled.context(ss.ConstantTorque(float(a), float(b)), p)
            for a, b in rng.uniform(-8, 8, (20, 2))]

    def run(ctx):
        stats = np.zeros(integrate.N_STATS)
        compiled.run_kernel(m, "ROS", ctx, x0, edges, ts, out, stats, rtol=1e-5, atol=1e-9,
                            cap=1e7)
        return stats[integrate.EVALS]

    run(runs[0])
    t0 = time.process_time()
    evals = sum(run(ctx) for ctx in runs for _ in range(5))
    cpu = time.process_time() - t0
    print(f"ROS run: {cpu / evals * 1e9:.0f} ns per evaluation, all included "
          f"({evals / 100:.0f} evaluations per run)")


if __name__ == "__main__":
    main()
