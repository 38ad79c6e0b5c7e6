"""The :class:`DriveLog` type: one robot run, every signal in SI on one clock.

Channels (all optional except the clock and the wheel speeds; REP-103 body axes, x forward,
y left, z up):

================ ====== ===================================================================
name             unit   meaning
================ ====== ===================================================================
t                s      the log clock, strictly increasing, uniform after :func:`resample`
wheel_left/right m/s    rim speed ``ω r`` of each side's wheels (encoders)
current_left/..  A      motor current of each side (BorealTC logs its magnitude)
cmd_vx, cmd_wz   m/s,   commanded body velocity (``geometry_msgs/Twist``)
                 rad/s
wz               rad/s  measured yaw rate (gyro z, positive turning left)
ax, ay           m/s²   specific force along body x, y (accelerometer, gravity included)
x, y, yaw        m, rad pose in a fixed odometry frame (``nav_msgs/Odometry``)
vx               m/s    forward speed from the odometry source
================ ====== ===================================================================

Resampling rule (:func:`resample`), causal, no look-ahead: the value on the new clock at
``t_k`` is the mean of the source samples in the interval ``(t_{k-1}, t_k]`` (a box filter
over the preceding interval: an anti-alias filter for the 100 Hz IMU that only uses the
past, and exactly what an encoder reports, counts over the interval); an interval holding
no source sample takes the last sample at or before ``t_k`` (zero-order hold). The first
clock tick keeps the last sample at or before it. Signals that start after the first tick
or stop before the last are cropped by :func:`common_span` (the overlap of all channels).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from ..vehicle import ParameterError

CHANNELS: dict[str, str] = {
    "wheel_left": "m/s", "wheel_right": "m/s",
    "current_left": "A", "current_right": "A",
    "cmd_vx": "m/s", "cmd_wz": "rad/s",
    "wz": "rad/s", "ax": "m/s^2", "ay": "m/s^2",
    "x": "m", "y": "m", "yaw": "rad", "vx": "m/s",
}
"""Every channel a :class:`DriveLog` may hold, with its SI unit."""

REQUIRED = ("wheel_left", "wheel_right")

DEFAULT_MAX_GAP = 1.0
"""s: the longest interval between two samples of one signal a reader accepts (a tenth of
a 10 s window; BorealTC's slowest signal comes every 0.154 s)."""


class LogError(ParameterError):
    """A log that cannot be read: the message names the file, the column and the row."""


@dataclass(frozen=True)
class DriveLog:
    """One run: the clock ``t`` (s) and channels of :data:`CHANNELS` as (N,) float arrays.

    Attributes
    ----------
    t : np.ndarray
        Sample times, s, strictly increasing.
    wheel_left, wheel_right : np.ndarray
        Rim speeds, m/s.
    current_left, current_right, cmd_vx, cmd_wz, wz, ax, ay, x, y, yaw, vx : np.ndarray or None
        Optional channels, units in :data:`CHANNELS`.
    name : str
        A short label (e.g. ``"ICE/pro_06"``).
    source : str
        The file(s) it came from.
    terrain : str
        Terrain label (BorealTC: the folder name), ``""`` when unknown.
    """

    t: np.ndarray
    wheel_left: np.ndarray
    wheel_right: np.ndarray
    current_left: np.ndarray | None = None
    current_right: np.ndarray | None = None
    cmd_vx: np.ndarray | None = None
    cmd_wz: np.ndarray | None = None
    wz: np.ndarray | None = None
    ax: np.ndarray | None = None
    ay: np.ndarray | None = None
    x: np.ndarray | None = None
    y: np.ndarray | None = None
    yaw: np.ndarray | None = None
    vx: np.ndarray | None = None
    name: str = ""
    source: str = ""
    terrain: str = ""
    meta: dict = field(default_factory=dict, compare=False)

    def __post_init__(self) -> None:
        n = len(self.t)
        check_series(self.source or self.name, "t", self.t, self.t, clock=True)
        for ch in CHANNELS:
            v = getattr(self, ch)
            if v is None:
                if ch in REQUIRED:
                    raise LogError(f"{self.source or self.name}: column {ch!r} is missing "
                                   f"(a drive log needs {list(REQUIRED)})")
                continue
            if len(v) != n:
                raise LogError(f"{self.source or self.name}: column {ch!r} has {len(v)} "
                               f"samples, the clock {n}")
            check_series(self.source or self.name, ch, v, self.t)

    def __len__(self) -> int:
        return len(self.t)

    @property
    def duration(self) -> float:
        """s, first to last sample."""
        return float(self.t[-1] - self.t[0])

    @property
    def dt(self) -> float:
        """Median sample interval, s."""
        return float(np.median(np.diff(self.t)))

    def has(self, channel: str) -> bool:
        return getattr(self, channel) is not None

    def channels(self) -> list[str]:
        """Names of the channels present."""
        return [c for c in CHANNELS if self.has(c)]

    def slice(self, i0: int, i1: int) -> DriveLog:
        """Samples ``i0 .. i1 - 1`` (clock not shifted)."""
        kw = {c: getattr(self, c)[i0:i1] for c in self.channels()}
        return replace(self, t=self.t[i0:i1], **kw)

    def describe(self) -> str:
        return (f"{self.name or self.source}: {len(self)} samples over {self.duration:.1f} s "
                f"(dt {self.dt:.3g} s), channels {', '.join(self.channels())}")


def check_series(source: str, column: str, values, t, clock: bool = False,
                 row_offset: int = 0) -> None:
    """Reject NaN/inf and (for the clock) non-increasing times, naming file, column and row.

    ``row_offset`` turns an array index into the file's row number in the message.
    """
    v = np.asarray(values, dtype=float)
    bad = np.flatnonzero(~np.isfinite(v))
    if bad.size:
        i = int(bad[0])
        raise LogError(f"{source}: column {column!r} row {i + row_offset}: value {v[i]} is "
                       "not a finite number")
    if clock and v.size > 1:
        d = np.diff(v)
        back = np.flatnonzero(d <= 0)
        if back.size:
            i = int(back[0]) + 1
            raise LogError(f"{source}: column {column!r} row {i + row_offset}: time {v[i]:.6g} s "
                           f"does not increase (previous {v[i - 1]:.6g} s)")


def check_gaps(source: str, column: str, t, max_gap: float, row_offset: int = 0) -> None:
    """Reject an interval between two samples longer than ``max_gap`` (s)."""
    d = np.diff(np.asarray(t, dtype=float))
    big = np.flatnonzero(d > max_gap)
    if big.size:
        i = int(big[0]) + 1
        raise LogError(f"{source}: column {column!r} row {i + row_offset}: gap of {d[i - 1]:.3g} "
                       f"s before t = {t[i]:.6g} s exceeds the allowed {max_gap:g} s "
                       "(max_gap)")


def resample(t_src, y_src, t_new) -> np.ndarray:
    """Causal interval mean of ``y_src(t_src)`` on ``t_new`` (module docstring rule).

    Values before the first source sample are NaN (to be cropped by :func:`common_span`).
    O(N log N): cumulative sums and binary search, so a 10-minute 100 Hz log takes
    milliseconds.
    """
    ts = np.asarray(t_src, dtype=float)
    ys = np.asarray(y_src, dtype=float)
    tn = np.asarray(t_new, dtype=float)
    hi = np.searchsorted(ts, tn, side="right")  # samples with ts <= t_k are [0, hi)
    lo = np.concatenate([[max(hi[0] - 1, 0)], hi[:-1]])  # (t_{k-1}, t_k]: [hi_{k-1}, hi_k)
    csum = np.concatenate([[0.0], np.cumsum(ys)])
    count = hi - lo
    out = np.full(len(tn), np.nan)
    some = count > 0
    out[some] = (csum[hi[some]] - csum[lo[some]]) / count[some]
    hold = (~some) & (hi > 0)
    out[hold] = ys[hi[hold] - 1]
    return out


def common_span(series: dict[str, tuple[np.ndarray, np.ndarray]]) -> tuple[float, float]:
    """Overlap ``[max first time, min last time]`` of ``{name: (t, y)}`` series, s."""
    t0 = max(float(t[0]) for t, _ in series.values())
    t1 = min(float(t[-1]) for t, _ in series.values())
    return t0, t1


def assemble(series: dict[str, tuple[np.ndarray, np.ndarray]], clock: np.ndarray, *,
             name: str, source: str, terrain: str = "", meta: dict | None = None) -> DriveLog:
    """A :class:`DriveLog` on ``clock`` (cropped to the overlap of all series) from
    ``{channel: (t, y)}`` source series, each resampled by :func:`resample`."""
    t0, t1 = common_span(series)
    keep = (clock >= t0 - 1e-9) & (clock <= t1 + 1e-9)
    grid = clock[keep]
    if grid.size < 2:
        raise LogError(f"{source}: the channels {sorted(series)} overlap on fewer than two "
                       f"clock ticks ({t0:.3f} s to {t1:.3f} s)")
    data = {ch: resample(t, y, grid) for ch, (t, y) in series.items()}
    return DriveLog(t=grid, name=name, source=source, terrain=terrain, meta=meta or {}, **data)


def uniform_clock(t: np.ndarray, dt: float | None = None) -> np.ndarray:
    """A uniform clock over ``t``'s span with step ``dt`` (default: ``t``'s median interval)."""
    step = float(np.median(np.diff(t))) if dt is None else float(dt)
    if not (math.isfinite(step) and step > 0):
        raise ParameterError(f"dt = {dt!r}: must be a positive number of seconds")
    n = math.floor((t[-1] - t[0]) / step + 1e-9)
    return t[0] + step * np.arange(n + 1)


__all__ = ["CHANNELS", "DEFAULT_MAX_GAP", "DriveLog", "LogError", "assemble", "check_gaps",
           "check_series", "common_span", "resample", "uniform_clock"]
