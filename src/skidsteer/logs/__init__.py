"""Drive logs of real robots: import, replay, fit a vehicle per terrain, cross-validate.

* :mod:`~skidsteer.logs.drivelog` — the :class:`DriveLog` type (SI, one clock) and the
  causal resampling rule;
* :mod:`~skidsteer.logs.readers` — BorealTC runs, generic CSV with a TOML column map,
  ROS 1/ROS 2/MCAP bags (optional extra ``skidsteer[logs]``: ``rosbags``);
* :mod:`~skidsteer.logs.replay` — prescribed-speed and torque replay through
  :func:`skidsteer.simulate`, the differential-drive and constant-ICR baselines;
* :mod:`~skidsteer.logs.fit` — per-terrain fit with confidence intervals, prediction,
  leave-one-run-out cross-validation;
* :mod:`~skidsteer.logs.cli` — ``skidsteer logs fit|predict|crossval``.

See ``docs/logs.md``.
"""

from __future__ import annotations

import importlib

PRESET = "husky_a200"
"""The vehicle preset a drive-log fit starts from unless given one."""

FORMATS = ("borealtc", "csv", "bag")
"""Log formats :func:`.readers.read_log` reads."""

DEFAULT_WINDOW = 6.0
"""s: length of one replay window."""

DIG_LENGTHS: tuple[float, ...] = (0.0, 0.125, 0.25, 0.5, 1.0, 2.0)
"""m: dig lengths L (``[contact] dig_length``, :func:`skidsteer.physics.contact.dig_rate`; 0: no
dig-in) among which each fit chooses, with the contact law, by the training yaw-rate error
(:func:`.fit.fit_laws`): soft ground that digs in under a spinning wheel (snow) and ground that
does not (ice, sandy loam) are told apart by the logs. A factor-2 grid around the 0.5 m that
a kinematic surrogate chose on snow (docs/notes/2026-12-23-drive-logs.md; that study saw every
run, so the grid is not blind to the held-out runs, though every choice within it is made
per fold on the training runs only). 0.125 m was added when the snow folds' training runs
chose the grid's shortest length then, 0.25 m, in 8 of 9 folds."""

DEFAULT_MAX_WINDOWS: int | None = None
"""Windows per run used by fit and cross-validation: None, every window of every run, the
last partial one included (a number: that many full windows spread over each run, for a
quick look; docs/logs.md)."""

_EXPORTS = {
    # public name: module; imported on first use (PEP 562), so that `skidsteer logs --help`
    # imports neither numpy nor the fit
    "CHANNELS": "drivelog", "DriveLog": "drivelog", "LogError": "drivelog",
    "resample": "drivelog",
    "CrossValidation": "fit", "Prediction": "fit", "TerrainFit": "fit", "crossval": "fit",
    "fit_logs": "fit", "predict": "fit",
    "read_bag": "readers", "read_borealtc": "readers", "read_csv": "readers",
    "read_log": "readers",
}


def __getattr__(name: str):
    if name in _EXPORTS:
        value = getattr(importlib.import_module(f".{_EXPORTS[name]}", __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = ["CHANNELS", "DEFAULT_MAX_WINDOWS", "DEFAULT_WINDOW", "DIG_LENGTHS", "FORMATS",
           "PRESET", "CrossValidation", "DriveLog", "LogError", "Prediction", "TerrainFit",
           "crossval", "fit_logs", "predict", "read_bag", "read_borealtc", "read_csv",
           "read_log", "resample"]
