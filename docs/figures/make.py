"""Regenerate the PNGs under docs/figures/ that README.md and docs/ show.

Usage (from the repository root; a few minutes, most of it the thesis listing on the compiled
backend and MuJoCo; without numba or mujoco those variants show as stalled or not run)::

    PYTHONPATH=src python docs/figures/make.py

Writes, at 100 dpi:

* ``validation.png`` — :func:`skidsteer.workflows.validate.figure` of every validation row and variant
  (the report's first figure);
* ``curve-paths.png``, ``straight-distance.png`` — the report's path figures of the curve and
  straight runs (:func:`skidsteer.views.report.draw_paths`);
* ``compare-curve.png`` — ``skidsteer compare curve --model slip``'s figure
  (:meth:`skidsteer.workflows.compare.ComparisonResult.plot`), where mujoco is installed; it also prints
  the spread of MuJoCo's wheel loads about their running mean that docs/mujoco.md quotes.
"""

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from scipy.ndimage import uniform_filter1d

import skidsteer as ss
from skidsteer.views import plots, report
from skidsteer.workflows import validate

OUT = Path(__file__).resolve().parent
DPI = 100


def main() -> None:
    vehicle = ss.pioneer3at()
    trajectories: dict = {}
    rows = validate.validation_rows(vehicle, trajectories=trajectories)
    print(validate.format_table(rows))
    fig = validate.figure(rows)
    plots.save_figure(fig, OUT / "validation.png", dpi=DPI)
    plt.close(fig)
    for run, name in (("curve", "curve-paths"), ("straight", "straight-distance")):
        fig, _ = report.draw_paths(run, trajectories[run])
        plots.save_figure(fig, OUT / f"{name}.png", dpi=DPI)
    try:
        from skidsteer.workflows.compare import LOAD_WINDOW, compare

        result = compare(vehicle, "curve", model="slip")
    except ImportError as e:
        print(f"compare-curve.png not redrawn: {e}")
    else:
        # the chatter figure docs/mujoco.md quotes: MuJoCo's loads about their running mean
        dev = np.concatenate([
            result.mujoco.outputs[k] - uniform_filter1d(result.mujoco.outputs[k], round(
                LOAD_WINDOW / np.median(np.diff(result.mujoco.t))), mode="nearest")
            for k in ("N1", "N2", "N3", "N4")])
        lo, hi = np.percentile(dev, (5, 95))
        print(f"MuJoCo loads about their {LOAD_WINDOW:g} s running mean, curve, slip drive: "
              f"5-95 % from {lo:+.1f} N to {hi:+.1f} N")
        fig = result.plot()
        plots.save_figure(fig, OUT / "compare-curve.png", dpi=DPI)
        plt.close(fig)
    for p in sorted(OUT.glob("*.png")):
        print(f"wrote {p} ({p.stat().st_size // 1024} KiB)")


if __name__ == "__main__":
    main()
