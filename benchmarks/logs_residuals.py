"""What the BorealTC gyro holds beyond a constant steering efficiency (docs/logs.md, section 4).

On the replay windows the fit uses (:func:`skidsteer.logs.replay.windows`, 6 s, 3 a run), per
terrain folder:

* **χ by turn ratio**: the least-squares steering efficiency ``χ = Σ ψ̇ d / Σ d²`` (``d`` the
  differential-drive yaw rate ``(v_R − v_L)/t``) on the ticks whose turn ratio
  ``κ = |v_R − v_L| / (|v_R + v_L| + |v_R − v_L|)`` (0 straight, 1 spinning in place) falls
  in each bin, turning ticks only (``|v_R − v_L| > 0.1 m/s``, the data README's rule);
* **noise floor**: the RMS of the constant-χ residual, and its white part, estimated as
  ``√(mean(Δr²)/2)`` from the residual's tick-to-tick differences (for white noise of RMS σ
  that is σ; a slowly varying error adds little), with the residual's lag-1 autocorrelation;
* **lag**: leave-one-run-out RMSE of ``ψ̇ ≈ Σ_j c_j d_{k−j}`` on every tick of the runs, with
  no lag (the constant-χ model) and with one and two ticks of lag: how much a linear yaw
  transient could gain at most.

::

    PYTHONPATH=src python benchmarks/logs_residuals.py /path/to/borealtc/{ASPHALT,FLOORING,ICE,SANDY_LOAM,SNOW}
"""

from __future__ import annotations

import argparse
import itertools
from pathlib import Path

import numpy as np

import skidsteer as ss
from skidsteer.logs import read_borealtc
from skidsteer.logs.fit import TURNING_SPEED_DIFFERENCE
from skidsteer.logs.replay import differential_drive, windows

PRESET = Path(ss.__file__).parent / "data" / "husky_a200.toml"
BINS = (0.0, 0.3, 0.6, 0.95, 1.0 + 1e-9)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("dirs", nargs="+")
    args = ap.parse_args(argv)
    v = ss.load(PRESET)
    track = v.geometry.track
    print("| terrain | χ by turn ratio κ (ticks) | χ residual RMS | white part | lag-1 "
          "autocorr. | LORO RMSE lag 0 / 1 / 2 ticks |")
    print("|---|---|---|---|---|---|")
    for d in args.dirs:
        logs = [read_borealtc(f) for f in sorted(Path(d).glob("pro_*.csv"))]
        wins = [w for log in logs for w in windows(log, 6.0, 3)]
        dd = np.concatenate([differential_drive(v, w) for w in wins])
        y = np.concatenate([w.wz[1:] for w in wins])
        vs = np.concatenate([0.5 * (w.wheel_left[1:] + w.wheel_right[1:]) for w in wins])
        half = 0.5 * np.abs(dd) * track
        kappa = half / (np.abs(vs) + half + 1e-12)
        turning = np.abs(dd) * track > TURNING_SPEED_DIFFERENCE
        cells = []
        for lo, hi in itertools.pairwise(BINS):
            s = turning & (kappa >= lo) & (kappa < hi)
            if s.sum() >= 20:
                cells.append(f"{lo:.2f}–{min(hi, 1):.2f}: {dd[s] @ y[s] / (dd[s] @ dd[s]):.2f} "
                             f"({s.sum()})")
        chi = float(dd @ y / (dd @ dd))
        res = [w.wz[1:] - chi * differential_drive(v, w) for w in wins]
        r = np.concatenate(res)
        white = np.sqrt(np.mean(np.concatenate([np.diff(x) for x in res]) ** 2) / 2)
        ac = np.nanmean([np.corrcoef(x[1:], x[:-1])[0, 1] for x in res if x.std() > 0])
        loro = []
        for lag in (0, 1, 2):
            feats = []
            for log in logs:
                dl = (log.wheel_right - log.wheel_left) / track
                cols = [dl[2 - j:len(dl) - j] for j in range(lag + 1)]
                feats.append((np.column_stack(cols), log.wz[2:]))
            err = []
            for i in range(len(logs)):
                xt = np.vstack([f[0] for j, f in enumerate(feats) if j != i])
                yt = np.concatenate([f[1] for j, f in enumerate(feats) if j != i])
                c = np.linalg.lstsq(xt, yt, rcond=None)[0]
                err.append(feats[i][1] - feats[i][0] @ c)
            loro.append(float(np.sqrt(np.mean(np.concatenate(err) ** 2))))
        print(f"| {logs[0].terrain} | {'; '.join(cells)} | {np.sqrt(np.mean(r * r)):.4f} | "
              f"{white:.4f} | {ac:.2f} | {loro[0]:.4f} / {loro[1]:.4f} / {loro[2]:.4f} |",
              flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
