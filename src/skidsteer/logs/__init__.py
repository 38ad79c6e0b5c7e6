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

from .drivelog import CHANNELS, DriveLog, LogError, resample
from .fit import CrossValidation, Prediction, TerrainFit, crossval, fit_logs, predict
from .readers import read_bag, read_borealtc, read_csv, read_log

__all__ = ["CHANNELS", "CrossValidation", "DriveLog", "LogError", "Prediction", "TerrainFit",
           "crossval", "fit_logs", "predict", "read_bag", "read_borealtc", "read_csv",
           "read_log", "resample"]
