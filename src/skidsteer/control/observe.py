"""What a controller sees: :class:`Observation`, and :class:`Sensor` (noise, quantisation,
latency; seeded).

Frames and units (REP-103): pose in the terrain-plane frame of :mod:`skidsteer.physics.terrain`
(``x, y`` m, ``yaw`` rad about the plane normal; on flat ground these are world coordinates),
the world pose ``(X, Y, Z, roll, pitch, yaw)`` (m, rad), body velocities ``vx, vy`` (m/s) and
``wz`` (rad/s) in body axes, wheel angular speeds ``omega_left, omega_right`` (rad/s, one per
side: each side's two wheels are chained).

The sensor model, applied in this order: latency (the observation at ``t`` reports the true
state at ``t − latency``, taken from the plant's output samples, so ``latency`` is rounded to
the output grid; before the start, the initial state), additive zero-mean Gaussian noise of a
standard deviation per channel, and quantisation to a resolution per channel
(``round(value / q) q``; e.g. an encoder's rad/s per count and sample period). One
``numpy.random.default_rng(seed)`` stream, so a seeded run repeats exactly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from ..vehicle import ParameterError

CHANNELS = ("x", "y", "yaw", "vx", "vy", "wz", "omega_left", "omega_right")
"""Noisy / quantised channels of an observation (units in the module docstring)."""


@dataclass(frozen=True)
class Observation:
    """One observation at time ``t`` (s); units and frames in the module docstring."""

    t: float
    x: float
    y: float
    yaw: float
    vx: float
    vy: float
    wz: float
    omega_left: float
    omega_right: float
    pose: tuple[float, ...] = ()
    """World pose ``(X, Y, Z, roll, pitch, yaw)`` (m, rad), noise-free, at the latency."""


@dataclass(frozen=True)
class Sensor:
    """Noise (standard deviation per channel, in the channel's unit), quantisation (resolution
    per channel), latency (s) and seed. Default: a perfect, immediate sensor."""

    noise: dict = field(default_factory=dict)
    resolution: dict = field(default_factory=dict)
    latency: float = 0.0
    seed: int | None = 0

    def __post_init__(self) -> None:
        for what, table in (("noise", self.noise), ("resolution", self.resolution)):
            for k, v in table.items():
                if k not in CHANNELS:
                    raise ParameterError(f"sensor.{what}[{k!r}]: unknown channel; channels are "
                                         f"{list(CHANNELS)}")
                if isinstance(v, bool) or not (isinstance(v, (int, float))
                                               and math.isfinite(v) and v >= 0):
                    raise ParameterError(f"sensor.{what}[{k!r}] = {v!r}: must be a finite "
                                         "number >= 0")
        if isinstance(self.latency, bool) or not (isinstance(self.latency, (int, float))
                                                  and math.isfinite(self.latency)
                                                  and self.latency >= 0):
            raise ParameterError(f"sensor.latency = {self.latency!r} s: must be finite and >= 0")

    def rng(self) -> np.random.Generator:
        return np.random.default_rng(self.seed)

    def corrupt(self, obs: Observation, rng: np.random.Generator) -> Observation:
        """``obs`` with this sensor's noise and quantisation applied (latency is the loop's)."""
        if not self.noise and not self.resolution:
            return obs
        vals = {}
        for ch in CHANNELS:
            v = getattr(obs, ch)
            sd = self.noise.get(ch, 0.0)
            if sd > 0:
                v = v + sd * rng.standard_normal()
            q = self.resolution.get(ch, 0.0)
            if q > 0:
                v = round(v / q) * q
            vals[ch] = float(v)
        return replace(obs, **vals)
