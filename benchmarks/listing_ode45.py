"""The thesis listing as printed, run through 5 s under GNU Octave's ode45 rules.

Straight (3.4362 N·m a side) and curve (left −5, right 9 N·m) on flat ground, from rest,
ode45's default tolerances (rtol 1e-3, atol 1e-6), no evaluation cap (Octave has none).
Plain Python: about 7 M evaluations a run (≈ 7 min each on one core). Run::

    PYTHONPATH=src python benchmarks/listing_ode45.py [straight|curve]
"""

from __future__ import annotations

import math
import sys
import time

import numpy as np

from skidsteer import integrate as I
from skidsteer import listing as L
from skidsteer.vehicle import pioneer3at

RUNS = {"straight": (3.4362, 3.4362), "curve": (-5.0, 9.0)}


def lderiv(t, y, out, ctx):
    """The listing's ``diffa1a12`` in the ``deriv(t, y, out, ctx)`` form."""
    da = L.diffa1a12(y, ctx[0], ctx[1], ctx[2])[0]
    for i in range(12):
        out[i] = da[i]
    return all(math.isfinite(v) for v in da)


def main(names):
    p = L.make_params(pioneer3at())
    ts = np.linspace(0, 5, 51)
    for name in names:
        tl, tr = RUNS[name]
        t0 = time.perf_counter()
        s = I.integrate(lderiv, (tl, tr, p), np.zeros(12), ts, method="ode45", rtol=1e-3,
                        atol=1e-6, max_evals=math.inf, check=False)
        d = math.hypot(s.y[-1, 6], s.y[-1, 7])
        print(f"{name}: {I.STATUS_NAMES[s.status]} at t = {s.t_reached:g} s, "
              f"{s.evaluations} evaluations, {s.steps} steps, {s.rejected} rejected, "
              f"{time.perf_counter() - t0:.0f} s wall; CG displacement {d:.6g} m, "
              f"end X, Y = {s.y[-1, 6]:.6g}, {s.y[-1, 7]:.6g} m, yaw {s.y[-1, 11]:.6g} deg")


if __name__ == "__main__":
    main(sys.argv[1:] or list(RUNS))
