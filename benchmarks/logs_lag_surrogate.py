"""Which form of lag the BorealTC gyro wants (docs/logs.md, "What was tried"): a quick
kinematic surrogate of the tread lag, no simulation.

On the fit's windows (6 s, three a run) the yaw rate is predicted as ``χ (ū_R − ū_L)/t``:
the constant-χ baseline with each side's rim speed passed through a first-order lag that
starts at the window's first logged rim speeds; ``ū`` is the lagged speed's mean over each
log interval (exact for the piecewise-constant speeds). χ is fitted leave one run out, as in
the cross-validation. Forms:

* ``chi``: no lag (the constant-χ baseline itself);
* ``tau=…``: a fixed time constant τ (s), the form :func:`skidsteer.contact.tread_relaxation`
  took;
* ``sig=…``: Pacejka's relaxation length σ (m), time constant ``σ/√(u² + v_min²)`` at the
  rim speed u (v_min = 1 cm/s), whose lag grows without bound as a wheel slows down;
* ``wn=…,z=…``: a second-order response ``ÿ + 2ζω_n ẏ + ω_n² y = ω_n² u`` (ω_n in rad/s,
  damping ζ), which overshoots for ζ < 1: what a lagging lateral force (a tyre's lateral
  relaxation) would do to the yaw at a spin-up, the resisting moment building up after the
  driving one. It starts at rest at the window's first rim speeds; its interval means are
  exact (the matrix exponential of the system with the input and the state's integral).

Prints each form's held-out RMSE over the baseline's, per terrain (below 1: better)::

    PYTHONPATH=src python benchmarks/logs_lag_surrogate.py /path/to/borealtc/{ASPHALT,...}
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

import skidsteer as ss
from skidsteer.logs import read_borealtc
from skidsteer.logs.replay import windows

PRESET = Path(ss.__file__).parent / "data" / "husky_a200.toml"


def lagged_dd(w, track, time_constant) -> np.ndarray:
    """``(ū_R − ū_L)/t`` on ticks 1..n-1 of window ``w`` with each side lagged."""
    dt = float(np.mean(np.diff(w.t)))
    z = [float(w.wheel_left[0]), float(w.wheel_right[0])]
    out = []
    for u in zip(w.wheel_left[1:], w.wheel_right[1:]):
        mean = []
        for side in (0, 1):
            tc = time_constant(u[side])
            if tc > 0:
                e = np.exp(-dt / tc)
                mean.append(u[side] + (z[side] - u[side]) * tc / dt * (1 - e))
                z[side] = u[side] + (z[side] - u[side]) * e
            else:
                mean.append(u[side])
                z[side] = u[side]
        out.append((mean[1] - mean[0]) / track)
    return np.array(out)


def second_order_dd(w, track, wn: float, zeta: float) -> np.ndarray:
    """``(ū_R − ū_L)/t`` on ticks 1..n-1 of window ``w``, each side through the second-order
    response (module docstring); ``ū`` its exact mean over each log interval."""
    from scipy.linalg import expm

    dt = float(np.mean(np.diff(w.t)))
    # states (y, ẏ, ∫y, u): u constant over an interval, ∫y reset at each interval's start
    a = np.zeros((4, 4))
    a[0, 1] = 1.0
    a[1] = [-wn * wn, -2 * zeta * wn, 0.0, wn * wn]
    a[2, 0] = 1.0
    e = expm(a * dt)
    out = []
    for u in (w.wheel_left, w.wheel_right):
        x = np.array([float(u[0]), 0.0, 0.0, 0.0])
        means = []
        for uk in u[1:]:
            x[2], x[3] = 0.0, float(uk)
            x = e @ x
            means.append(x[2] / dt)
        out.append(np.array(means))
    return (out[1] - out[0]) / track


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("dirs", nargs="+")
    args = ap.parse_args(argv)
    track = ss.load(PRESET).geometry.track
    forms = {"chi": lambda u: 0.0}
    for tau in (0.05, 0.1, 0.2, 0.3):
        forms[f"tau={tau:g}"] = lambda u, tau=tau: tau
    for sig in (0.03, 0.1, 0.3):
        forms[f"sig={sig:g}"] = lambda u, sig=sig: sig / float(np.hypot(u, 0.01))
    for wn in (6.0, 12.0, 20.0):
        for zeta in (0.3, 0.7):
            forms[f"wn={wn:g},z={zeta:g}"] = (wn, zeta)
    print("| terrain | " + " | ".join(forms) + " | constant χ RMSE (rad/s) |")
    print("|---|" + "---|" * (len(forms) + 1))
    for d in args.dirs:
        logs = [read_borealtc(f) for f in sorted(Path(d).glob("pro_*.csv"))]
        wins = [(i, w) for i, log in enumerate(logs) for w in windows(log, 6.0, 3)]
        run = np.concatenate([np.full(len(w) - 1, i) for i, w in wins])
        y = np.concatenate([w.wz[1:] for _, w in wins])
        res = {}
        for name, tc in forms.items():
            x = np.concatenate([second_order_dd(w, track, *tc) if isinstance(tc, tuple)
                                else lagged_dd(w, track, tc) for _, w in wins])
            pred = np.empty_like(y)
            for r in np.unique(run):
                tr = run != r
                pred[~tr] = (x[tr] @ y[tr]) / (x[tr] @ x[tr]) * x[~tr]
            res[name] = float(np.sqrt(np.mean((pred - y) ** 2)))
        print(f"| {logs[0].terrain} | " + " | ".join(f"{res[k] / res['chi']:.3f}" for k in forms)
              + f" | {res['chi']:.4f} |", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
