"""The measurement floor of the drive-log yaw-rate scores (benchmarks/logs_floor.py,
docs/logs.md section 4) on synthetic runs whose parts are known."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

from skidsteer.logs import drivelog

_spec = importlib.util.spec_from_file_location(
    "logs_floor", Path(__file__).resolve().parents[1] / "benchmarks" / "logs_floor.py")
floor = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(floor)

TICK = 1 / 6.5      # s: BorealTC's wheel-speed interval
IMU = 0.01          # s: its gyro's
TRACK = 0.5708      # m: the Husky preset's
TICKS = 600


def synthetic(noise: float = 0.0, sine: float = 0.0, chi: float = 0.6, tau: float = 0.3,
              seed: int = 1) -> tuple[drivelog.DriveLog, np.ndarray, np.ndarray]:
    """A run of random rim-speed steps (each logged value held over the interval before its
    tick, as an encoder counts), the gyro at 100 Hz the exact first-order response
    ``chi (v_R − v_L)/t`` through a lag ``tau`` (s), plus white noise of std ``noise`` and a
    10 Hz sine of amplitude ``sine`` (rad/s): the log, the raw gyro's times and values."""
    rng = np.random.default_rng(seed)
    t_tick = TICK * np.arange(TICKS)
    hold = np.repeat(rng.uniform(-0.5, 0.5, (TICKS // 10 + 1, 2)), 10, axis=0)[:TICKS]
    vl, vr = hold[:, 0], hold[:, 1]
    t_imu = IMU * np.arange(int(t_tick[-1] / IMU) + 1)
    k = np.minimum(np.searchsorted(t_tick, t_imu, side="left"), TICKS - 1)
    x = chi * (vr[k] - vl[k]) / TRACK             # the speed of the interval holding t
    a = np.exp(-IMU / tau)
    w = np.empty_like(x)
    w[0] = x[0]
    for i in range(1, len(x)):                    # exact for x held over each 0.01 s step
        w[i] = a * w[i - 1] + (1 - a) * x[i]
    w = w + noise * rng.standard_normal(len(w)) + sine * np.sin(2 * np.pi * 10 * t_imu)
    log = drivelog.assemble({"wheel_left": (t_tick, vl), "wheel_right": (t_tick, vr),
                             "wz": (t_imu, w)}, t_tick, name="synthetic", source="test")
    return log, t_imu, w


def _rms(parts: dict, key: str) -> float:
    return float(np.sqrt(parts[key] / parts["ticks"]))


def _parts(log, t_imu, w) -> dict:
    return floor.floor_parts(log, t_imu, w, TRACK, floor.taps_for([log]))


def test_white_noise_in_the_tick_mean():
    """0.02 rad/s white gyro noise: a tick mean of about 15.4 samples keeps 0.02/√15.4;
    the estimate from second differences finds it under a turning signal, and the oracle,
    which explains the linear response, is left with about that noise."""
    sigma = 0.02
    log, t_imu, w = synthetic(noise=sigma)
    p = _parts(log, t_imu, w)
    expect = sigma / np.sqrt(TICK / IMU)
    # 9,000 samples estimate σ to about 2 %; the turning signal's second differences add
    # about 1e-5 rad/s: 10 % would fail a wrong factor (√6 against 6 is 2.4x)
    assert _rms(p, "white") == pytest.approx(expect, rel=0.1)
    # the in-sample fit of 41 coefficients on 599 ticks takes about 3.5 % of the noise's RMS;
    # the lag's FIR truncation after 3 s is e^-10: the oracle's error is the noise, 15 %
    assert _rms(p, "oracle_run") == pytest.approx(expect, rel=0.15)
    assert _rms(p, "differential_drive") > 10 * expect  # the run does turn


def test_noise_free_linear_run_is_explained_by_the_oracle():
    """Without noise the yaw rate is nearly a linear function of the past logged speeds: the
    oracle leaves under 1 % of ideal differential drive's error (χ's 40 %), on one run and on
    two runs fitted together."""
    log, t_imu, w = synthetic()
    p = _parts(log, t_imu, w)
    dd = _rms(p, "differential_drive")
    # not zero: a 0.154 s tick holds 15 or 16 gyro samples at a phase that drifts against
    # the 0.01 s clock, which no fixed FIR of the ticks knows (0.4 % of dd on this seed);
    # a one-tick misalignment of the taps leaves tens of per cent
    assert _rms(p, "oracle_run") < 0.01 * dd
    other = synthetic(seed=2)[0]
    both = floor.terrain_oracles([log, other], TRACK, floor.taps_for([log]))
    assert np.sqrt(both[0]["oracle_terrain"] / p["ticks"]) < 0.01 * dd


def test_content_above_the_tick_nyquist_is_found_and_not_predicted():
    """A 10 Hz sine of 0.05 rad/s (above the ticks' 3.25 Hz Nyquist frequency): the tick mean
    over 0.154 s keeps sinc(10 Hz × 0.154 s) = 0.206 of its amplitude, RMS 0.05·0.206/√2;
    ``above_nyquist`` finds it, and no wheel-speed FIR predicts it."""
    log, t_imu, w = synthetic(sine=0.05)
    p = _parts(log, t_imu, w)
    expect = 0.05 * abs(np.sinc(10 * TICK)) / np.sqrt(2)
    # 599 tick phases of the 10 Hz sine average its RMS to well within 2 %; the filter's
    # transition band leaks a little of the turning signal: 10 %
    assert _rms(p, "above_nyquist") == pytest.approx(expect, rel=0.1)
    # the in-sample fit of 41 coefficients takes about 3.5 % of an unrelated signal's RMS,
    # more by chance correlation with the 60 speed levels: 15 %
    assert _rms(p, "oracle_run") == pytest.approx(expect, rel=0.15)
