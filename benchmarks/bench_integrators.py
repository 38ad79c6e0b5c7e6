"""Steps and wall time of dp45 against ROS34PW2, side by side, compiled (numba).

Problems: Van der Pol µ = 1000 over [0, 1000] (one relaxation jump), and the compiled Coulomb
model's derivative (:func:`skidsteer.fast.derivative`) on the curve run (5 s), both at
rtol = 1e-6, atol = 1e-9 (Van der Pol: atol = 1e-6). Wall times are the best of 3 after a
warm-up call (compilation excluded). Run::

    PYTHONPATH=src python benchmarks/bench_integrators.py
"""

from __future__ import annotations

import time

import numpy as np

from skidsteer import integrate as I


def vdp(t, y, out, ctx):
    mu = ctx[0]
    out[0] = y[1]
    out[1] = mu * (1 - y[0] ** 2) * y[1] - y[0]
    return True


derivative = None
"""Set in :func:`main` to :func:`skidsteer.fast.derivative`, compiled."""


def coulomb(t, y, out, ctx):
    """The Coulomb model's compiled derivative in the ``deriv(t, y, out, ctx)`` form."""
    return derivative(t, y, out, ctx[0], ctx[1], ctx[2], ctx[3], ctx[4], ctx[5])


def best_of(fn, n=3):
    fn()
    best = np.inf
    for _ in range(n):
        t0 = time.perf_counter()
        r = fn()
        best = min(best, time.perf_counter() - t0)
    return best, r


def row(name, method, sol, wall, ref=None):
    err = "" if ref is None else f"{np.max(np.abs(sol.y - ref)):.2e}"
    print(f"| {name} | {method} | {sol.steps} | {sol.rejected} | {sol.evaluations} | "
          f"{wall * 1e3:.2f} ms | {err} |")


def main():
    import numba

    print("| problem | method | steps | rejected | evaluations | wall | max dev. from dp45 |")
    print("|---|---|---|---|---|---|---|")
    dv = numba.njit(cache=True)(vdp)
    ts = np.linspace(0, 1000, 101)
    sols = {}
    for m, kw in (("dp45", {"atol": 1e-6}), ("ros", {"atol": 1e-6})):
        wall, s = best_of(lambda m=m, kw=kw: I.integrate(dv, (1000.0,), [2.0, 0.0], ts,
                                                         method=m, compiled=True, rtol=1e-6,
                                                         max_evals=10**8, **kw))
        sols[m] = s
        row("Van der Pol µ=1000", m, s, wall, None if m == "dp45" else sols["dp45"].y)

    from skidsteer.model import make_params

    from skidsteer import fast
    from skidsteer.scenarios import prepare_run
    from skidsteer.vehicle import pioneer3at

    run = prepare_run(pioneer3at(), "curve", None, None, None, None)
    p = fast.flat_params(make_params(run.vehicle, run.terrain, None))
    times, left, right, linear = fast.schedule_arrays(run.inputs)
    ctx = (times, left, right, linear, False, p)
    k = fast.kernels()

    global derivative
    derivative = k.derivative  # the compiled model derivative, resolved when coulomb compiles
    cd = numba.njit(cache=False)(coulomb)
    y0 = np.zeros(6)
    ts = np.linspace(0, run.duration, 501)
    ref = None
    for m, kw in (("dp45", {}), ("ros", {}), ("ros", {"jac_range": (3, 6)})):
        wall, s = best_of(lambda m=m, kw=kw: I.integrate(cd, ctx, y0, ts, method=m,
                                                         compiled=True, rtol=1e-6, atol=1e-9,
                                                         max_evals=10**8, **kw))
        label = m + (" (J on velocities)" if kw else "")
        row("Coulomb curve 5 s", label, s, wall, ref)
        if ref is None:
            ref = s.y


if __name__ == "__main__":
    main()
