"""Does the BorealTC gyro remember how long the wheels have spun? (docs/logs.md, "What was
tried"): kinematic surrogates of three model changes, no simulation.

On the fit's windows (6 s, three a run, :func:`skidsteer.logs.replay.windows`), the yaw rate
is predicted from the logged rim speeds ``u_L, u_R`` (m/s) and the track ``t`` (m), with
``d = (u_R − u_L)/t`` the ideal differential drive's yaw rate (rad/s). Every coefficient
and every choice (the delay, the length ``L``) is fitted leave one run out: on the other
runs of the terrain only, as in ``skidsteer logs crossval``. Forms:

* ``chi``: ``ψ̇ = χ d``, the constant-χ baseline (the table's denominator);
* ``delay``: ``χ d(t − δ)`` with ``d`` held over each log interval and averaged over the
  gyro's interval ``(t_{k−1}, t_k]``, ``δ`` chosen per fold from
  :data:`DELAYS` (s; δ < 0 would use a later wheel reading, so only δ ≥ 0 are offered).
  The measurement-model check: if the encoder's reading described an earlier interval than
  the gyro's, a delay would gain;
* ``midpoint``: ``χ d̄`` with ``d̄_k = d_{k−1}/8 + 3 d_k/4 + d_{k+1}/8``, the interval means
  of the piecewise-linear speed through the interval midpoints (whose own interval means are
  the logged ones). It uses the next reading, so it is a diagnostic of the input's shape, not
  a predictor;
* ``currents``: ``χ d + c Δi`` with ``Δi = |i_R| sgn u_R − |i_L| sgn u_L`` (A), the signed
  current difference: whether the motor currents hold what the wheel speeds do not;
* ``kappa``: ``(c₀ + c₁ κ) d`` with the turn ratio ``κ = ½|u_R − u_L| / (½|u_R + u_L| +
  ½|u_R − u_L|)`` (0 straight, 1 spinning in place): a *memoryless* slip sinkage, a χ that
  is a function of the present slip (Lyasko, "Slip sinkage effect in soil–vehicle
  mechanics", J. Terramechanics 47(1), 2010: sinkage grows with the slip ratio, which for a
  skid-steer's sides grows with κ);
* ``dig``: ``χ₀ (1 − z) d`` with a *dig-in* state ``z ∈ [0, 1)`` that relaxes towards the
  turn ratio κ over a travel length ``L`` (m) of the wheels::

      ż = (½|u_R − u_L| (1 − z) − ½|u_R + u_L| z) / L

  i.e. it grows with the sides' slip travel (a side's rim speed relative to the body's
  centre, ``½|u_R − u_L|``, is its slip when the robot does not turn) and is worked off by
  travel over fresh ground (``½|u_R + u_L|``); its steady value is ``κ``. ``z = 1`` is a
  robot dug in so deep that the rut walls stop it turning. The sinkage of a slipping wheel
  grows with the slip (Lyasko 2010) but needs the wheel to excavate the soil first, which
  takes slip travel: the relaxation-length form of Pacejka's transient tyre ("Tire and
  Vehicle Dynamics", 7.2), applied to the sinkage. ``L`` is chosen per fold from
  :data:`DIG_LENGTHS` or left out ("off", the constant-χ baseline) by the training error.
  ``z`` runs from each run's start, on the logged rim speeds only (the past: no look-ahead,
  and nothing of the gyro), so a window that starts in the middle of a spin starts dug in.
  ``L → 0`` gives ``χ₀ (1 − κ) d``, the memoryless form. ``dig 0.5 m`` forces
  ``L = 0.5 m`` on every terrain (a diagnostic: the value snow's folds chose, so it is not
  a held-out result) to show what the state does where the ground does not give.

Prints each form's held-out RMSE over the baseline's per terrain (below 1: better), the
choices made per fold, and ``-o`` writes a plot of the snow runs that spin in place::

    PYTHONPATH=src python benchmarks/logs_dig_in.py /path/to/borealtc/{ASPHALT,...} -o dig.png
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

import skidsteer as ss
from skidsteer.logs import read_borealtc
from skidsteer.logs.replay import windows
from skidsteer.plots import save_figure

PRESET = Path(ss.__file__).parent / "data" / "husky_a200.toml"
DELAYS = (0.0, 0.04, 0.08, 0.154, 0.23)
"""s: candidate gyro delays of the ``delay`` form (0 to 1.5 log ticks)."""
DIG_LENGTHS = (0.1, 0.2, 0.3, 0.5, 1.0, 2.0, 4.0)
"""m: candidate relaxation lengths of the ``dig`` form."""
SUB = 40
"""Sub-samples per log interval for the delayed interval means."""


def turn_ratio(ul, ur) -> np.ndarray:
    half = 0.5 * np.abs(ur - ul)
    return half / (0.5 * np.abs(ur + ul) + half + 1e-12)


def dig_state(t, ul, ur, length) -> np.ndarray:
    """``z`` at every tick of a run (module docstring), exact for speeds held over each
    interval ``(t_{k−1}, t_k]``: a linear ODE with constant coefficients there."""
    z = np.zeros(len(t))
    for k in range(1, len(t)):
        a = 0.5 * abs(ur[k] - ul[k]) / length
        b = 0.5 * abs(ur[k] + ul[k]) / length
        s = a + b
        z[k] = z[k - 1] if s == 0 else a / s + (z[k - 1] - a / s) * np.exp(-s * (t[k] - t[k - 1]))
    return z


def delayed(t, d, delta) -> np.ndarray:
    """Mean over each ``(t_{k−1}, t_k]`` of ``d(s − δ)``, ``d`` held over log intervals."""
    dt = t[1] - t[0]
    s = t[:-1, None] + dt * (np.arange(SUB) + 0.5) / SUB
    j = np.clip(np.ceil((s - delta - t[0]) / dt - 1e-9).astype(int), 0, len(t) - 1)
    return np.concatenate([[d[0]], d[j].mean(axis=1)])


def window_ticks(log) -> np.ndarray:
    """Indices (into the run) of the scored ticks of the fit's windows."""
    idx = []
    for w in windows(log, 6.0, 3):
        i0 = int(np.searchsorted(log.t, w.t[0] - 1e-9))
        idx.append(np.arange(i0 + 1, i0 + len(w)))
    return np.concatenate(idx)


def loro(features: dict, y: list, choices) -> tuple[float, list, list]:
    """Held-out SSE of least squares on ``features[c][run]`` (ticks × columns), the choice
    ``c`` made per fold by the training SSE; returns (SSE, choices, held-out predictions)."""
    n = len(y)
    sse, picks, preds = 0.0, [], []
    for i in range(n):
        train = [j for j in range(n) if j != i]
        yt = np.concatenate([y[j] for j in train])
        best = None
        for c in choices:
            x = np.vstack([features[c][j] for j in train])
            coef = np.linalg.lstsq(x, yt, rcond=None)[0]
            s = float(np.sum((x @ coef - yt) ** 2))
            if best is None or s < best[0]:
                best = (s, c, coef)
        _, c, coef = best
        p = features[c][i] @ coef
        sse += float(np.sum((p - y[i]) ** 2))
        picks.append(c)
        preds.append((c, coef))
    return sse, picks, preds


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("dirs", nargs="+")
    ap.add_argument("-o", "--plot", help="PNG of the snow runs that spin in place")
    args = ap.parse_args(argv)
    track = ss.load(PRESET).geometry.track
    print("| terrain | χ RMSE (rad/s) | delay | midpoint | currents | κ, memoryless | dig-in | "
          "dig 0.5 m | δ per fold (s) | L per fold (m) | χ₀ (dig-in) |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    snow = None
    for folder in args.dirs:
        logs = [read_borealtc(f) for f in sorted(Path(folder).glob("pro_*.csv"))]
        ticks = [window_ticks(log) for log in logs]
        y = [log.wz[k] for log, k in zip(logs, ticks)]
        d = [(log.wheel_right - log.wheel_left) / track for log in logs]
        f_chi = {"chi": [di[k, None] for di, k in zip(d, ticks)]}
        sse0, _, p0 = loro(f_chi, y, ["chi"])
        f_delay = {dl: [delayed(log.t, di, dl)[k, None] for log, di, k in zip(logs, d, ticks)]
                   for dl in DELAYS}
        sse_d, pick_d, _ = loro(f_delay, y, DELAYS)
        f_mid = {"mid": [np.concatenate([[di[0]], di[:-2] / 8 + 0.75 * di[1:-1] + di[2:] / 8,
                                         [di[-1]]])[k, None] for di, k in zip(d, ticks)]}
        sse_m, _, _ = loro(f_mid, y, ["mid"])
        di_ = [np.abs(log.current_right) * np.sign(log.wheel_right)
               - np.abs(log.current_left) * np.sign(log.wheel_left) for log in logs]
        f_cur = {"cur": [np.column_stack([di[k], c[k]]) for di, c, k in zip(d, di_, ticks)]}
        sse_c, _, _ = loro(f_cur, y, ["cur"])
        f_kap = {"kappa": [np.column_stack([di[k], di[k] * turn_ratio(log.wheel_left,
                                                                      log.wheel_right)[k]])
                           for log, di, k in zip(logs, d, ticks)]}
        sse_k, _, _ = loro(f_kap, y, ["kappa"])
        zs = {L: [dig_state(log.t, log.wheel_left, log.wheel_right, L) for log in logs]
              for L in DIG_LENGTHS}
        f_dig = dict(f_chi)
        f_dig.update({L: [(di * (1 - z))[k, None] for di, z, k in zip(d, zs[L], ticks)]
                      for L in DIG_LENGTHS})
        sse_g, pick_g, pred_g = loro(f_dig, y, ["chi", *DIG_LENGTHS])
        chi0 = [float(c[0]) for L, c in pred_g if L != "chi"]
        sse_f, _, _ = loro({0.5: f_dig[0.5]}, y, [0.5])
        ratio = [np.sqrt(s / sse0) for s in (sse_d, sse_m, sse_c, sse_k, sse_g, sse_f)]
        n = sum(len(v) for v in y)
        terrain = logs[0].terrain
        print(f"| {terrain} | {np.sqrt(sse0 / n):.4f} | {ratio[0]:.3f} | {ratio[1]:.4f} | "
              f"{ratio[2]:.4f} | {ratio[3]:.3f} | {ratio[4]:.3f} | {ratio[5]:.3f} | "
              f"{', '.join(f'{p:g}' for p in pick_d)} | "
              f"{', '.join('off' if p == 'chi' else f'{p:g}' for p in pick_g)} | "
              f"{', '.join(f'{c:.2f}' for c in chi0) or '–'} |", flush=True)
        if terrain == "SNOW":
            snow = (logs, d, zs, pred_g, p0)
    if args.plot and snow is not None:
        plot(args.plot, *snow)
    return 0


def plot(path, logs, d, zs, pred_g, p0) -> None:
    import matplotlib.pyplot as plt

    spins = [i for i, log in enumerate(logs)
             if np.mean(turn_ratio(log.wheel_left, log.wheel_right) > 0.95) > 0.3][:4]
    fig, axes = plt.subplots(len(spins), 1, figsize=(10, 2.4 * len(spins)), squeeze=False)
    for ax, i in zip(axes[:, 0], spins):
        log = logs[i]
        L, c = pred_g[i]
        ax.plot(log.t, log.wz, lw=0.8, color="0.3", label="gyro (interval mean)")
        ax.step(log.t, p0[i][1][0] * d[i], where="pre", lw=1, label="constant χ (held out)")
        if L != "chi":
            ax.step(log.t, c[0] * (1 - zs[L][i]) * d[i], where="pre", lw=1,
                    label=f"dig-in, L = {L:g} m (held out)")
        ax.set_title(log.name, fontsize=9)
        ax.set_ylabel("yaw rate (rad/s)")
        ax.set_xlim(log.t[0], min(log.t[-1], log.t[0] + 40))
    axes[-1, 0].set_xlabel("time (s)")
    axes[0, 0].legend(fontsize=8, loc="upper right")
    fig.tight_layout()
    save_figure(fig, path, dpi=100)


if __name__ == "__main__":
    raise SystemExit(main())
