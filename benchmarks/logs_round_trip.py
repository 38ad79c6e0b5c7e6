"""Coverage of the fit's 95 % intervals on logs simulated from a known vehicle (docs/logs.md).

The round trip of ``tests/test_logs.py`` (one noise seed) repeated over ``--seeds`` seeds:
a known Husky (µx 0.3, µy/µx 0.7, f_r 0.1) driven through six speed levels, logged at 6.4 Hz
with gyro noise 0.01 rad/s, current noise 0.3 A and BorealTC's quantisation (0.0157 m/s,
0.131 A), fitted from the preset (µx = µy = 0.5, f_r = 0.05). Prints, per parameter, how
often the reported 95 % interval holds the true value, and the mean estimate and standard
error; then one fit of the same log with exact wheel speeds and no noise (what is left is the
fit's own bias)::

    PYTHONPATH=src python benchmarks/logs_round_trip.py [--seeds 20]
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))

from test_logs import _synthetic_log, husky

from skidsteer.logs.fit import fit_logs

LEVELS = np.repeat([(0.3, 0.3), (0.1, 0.4), (-0.2, 0.2), (0.35, 0.05), (0.25, -0.25),
                    (0.2, 0.35)], 13, axis=0)
"""The synthetic log's rim speeds (left, right), m/s, per tick, as in tests/test_logs.py."""

TRUTH = {"friction_coefficient": 0.3, "lateral_ratio": 0.7, "rolling_resistance": 0.1}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=20)
    args = ap.parse_args(argv)
    start = husky()
    truth = start.with_changes(**{"tyre.friction_coefficient": 0.3,
                                  "contact.lateral_friction_coefficient": 0.21,
                                  "tyre.rolling_resistance": 0.1})
    hits = {k: 0 for k in TRUTH}
    vals = {k: [] for k in TRUTH}
    ses = {k: [] for k in TRUTH}
    for seed in range(args.seeds):
        # the truth has no dig-in, and the table of docs/logs.md was made without one
        fit = fit_logs(start, [_synthetic_log(truth, np.random.default_rng(seed))],
                       window=6.0, max_windows=2, digs=(0.0,))
        for k, true in TRUTH.items():
            e = fit.parameters[k]
            lo, hi = e.ci95
            hits[k] += lo <= true <= hi
            vals[k].append(e.value)
            ses[k].append(e.stderr)
    print("| parameter | truth | mean estimate | mean standard error | 95 % interval holds "
          "the truth |")
    print("|---|---|---|---|---|")
    for k, true in TRUTH.items():
        print(f"| {k} | {true:g} | {np.mean(vals[k]):.4f} | {np.mean(ses[k]):.4f} | "
              f"{hits[k]} of {args.seeds} |")
    class Silent:  # an rng without noise
        def normal(self, mean, sd, n):
            return np.zeros(n)

    log = _synthetic_log(truth, Silent())
    exact = dataclasses.replace(log, wheel_left=np.concatenate([[LEVELS[0][0]], LEVELS[:, 0]]),
                                wheel_right=np.concatenate([[LEVELS[0][1]], LEVELS[:, 1]]))
    for name, lg in (("quantised speeds, no noise", log), ("exact speeds, no noise", exact)):
        fit = fit_logs(start, [lg], window=6.0, max_windows=2, digs=(0.0,))
        print(f"{name}: " + ", ".join(f"{k} {fit.parameters[k].value:.4f}" for k in TRUTH))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
