"""The current-driven replay's leave-one-run-out table (docs/logs-current.md).

    PYTHONPATH=src python benchmarks/logs_current.py /path/to/borealtc/{ASPHALT,FLOORING,ICE,SANDY_LOAM,SNOW}

Each terrain's runs, one held out at a time: the drive model (with the window's start) and
the ARX baseline (without and with the same start) fitted on every window of the others,
every tick of the held-out run predicted open loop from each 6 s window's first tick, scored
by skidsteer.logs.score.current_driven_scores (pooled RMSE and run mean, 95 % bootstrap
intervals over runs). The drive model's gains use the vehicle's geometry, mass, inertias and
motor only, none of which `logs fit` changes, so this is the `current_driven` of `skidsteer
logs crossval` on the same runs, at a fraction of its time.
"""

from __future__ import annotations

import sys
from importlib import resources
from pathlib import Path

from skidsteer.logs import read_borealtc
from skidsteer.logs.current import crossval_fold
from skidsteer.logs.score import current_driven_scores
from skidsteer.vehicle import load

KEYS = ("model", "arx", "arx_start", "hold")


def _cell(d: dict, k: str) -> str:
    lo, hi = d["ci95"][k]
    return f"{d[k]:.4f} [{lo:.3f}, {hi:.3f}]"


def main(dirs: list[str]) -> None:
    vehicle = load(resources.files("skidsteer").joinpath("data/husky_a200.toml"))
    print("| terrain | runs | figure | wheel speed RMSE (m/s): model | ARX | ARX + start | "
          "hold | yaw-rate RMSE (rad/s): model | ARX | ARX + start | hold |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for d in dirs:
        logs = [read_borealtc(p) for p in sorted(Path(d).glob("pro_*.csv"))]
        folds = []
        for i, log in enumerate(logs):
            folds.append(crossval_fold(vehicle, logs[:i] + logs[i + 1:], log))
            print(f"  {log.name}: model {folds[-1]['fits']['model']}", file=sys.stderr,
                  flush=True)
        s = current_driven_scores(folds)
        w, y = s["wheel_speed_rmse"], s["yaw_rate_rmse"]
        for label, ww, yy in (("pooled", w, y), ("run mean", w["run_mean"], y["run_mean"])):
            print(f"| {Path(d).name} | {len(logs)} | {label} | "
                  + " | ".join(_cell(ww, k) for k in KEYS) + " | "
                  + " | ".join(_cell(yy, k) for k in KEYS) + " |",
                  flush=True)


if __name__ == "__main__":
    main(sys.argv[1:])
