"""How far the cross-validation's model / χ ratios could move by chance (docs/logs.md, section 4).

Reads the JSON of ``skidsteer logs crossval ... -o cv.json`` and, per terrain, resamples the
held-out runs with replacement (:data:`DRAWS` bootstrap draws; a run is the unit, since a
run's ticks are not independent) and recomputes the pooled ratio
``√(Σ SSE_model / Σ SSE_χ)`` over the drawn runs (``SSE = RMSE² × ticks`` of each fold).
Prints the pooled ratio, its bootstrap 2.5–97.5 % range and the share of draws in which the
model is below χ. No simulation: it takes a second::

    PYTHONPATH=src python benchmarks/logs_ratio_spread.py cv.json
"""

from __future__ import annotations

import argparse
import json

import numpy as np

DRAWS = 10_000
SEED = 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("json", help="the -o output of skidsteer logs crossval")
    args = ap.parse_args(argv)
    with open(args.json, encoding="utf-8") as fh:
        terrains = json.load(fh)["terrains"]
    rng = np.random.default_rng(SEED)
    print("| terrain | runs | model / χ | bootstrap 2.5–97.5 % | draws with model below χ |")
    print("|---|---|---|---|---|")
    for t in terrains:
        folds = t["folds"]
        n = np.array([f["ticks"] for f in folds], dtype=float)
        sm = np.array([f["yaw_rate_rmse"]["model"] for f in folds]) ** 2 * n
        sc = np.array([f["yaw_rate_rmse"]["constant_icr"] for f in folds]) ** 2 * n
        pick = rng.integers(0, len(folds), size=(DRAWS, len(folds)))
        ratio = np.sqrt(sm[pick].sum(axis=1) / sc[pick].sum(axis=1))
        lo, hi = np.percentile(ratio, [2.5, 97.5])
        print(f"| {t['terrain']} | {len(folds)} | {np.sqrt(sm.sum() / sc.sum()):.4f} | "
              f"{lo:.4f}–{hi:.4f} | {np.mean(ratio < 1):.0%} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
