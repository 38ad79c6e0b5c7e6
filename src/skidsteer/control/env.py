"""Gymnasium environment ``skidsteer/SkidSteer-v0`` (:class:`SkidSteerEnv`; extra
``skidsteer[control]``): path tracking on any skidsteer model, one step per controller
period.

Registered on import of this module; ``gymnasium.make("skidsteer.control.env:skidsteer/SkidSteer-v0")``
imports and makes it in one call.

* **Action** ``a ∈ [−1, 1]²``: rim-speed commands ``u = a · u_max`` (m/s, left, right) for the
  vehicle's PI loop, held for one step (``1/rate`` s; zero-order hold), ``u_max`` the
  vehicle's rim-speed limit (:func:`skidsteer.control.paths.speed_limit`).
* **Observation** (float32, 9): the tracking error in the robot frame ``e_x, e_y`` (m,
  :func:`skidsteer.control.controllers.frame_error`), ``sin e_θ, cos e_θ``, body velocities
  ``v_x, v_y`` (m/s), ``ω_z`` (rad/s), and the reference's ``v_r`` (m/s), ``ω_r`` (rad/s).
* **Reward** per step: ``−(|e_p|² / (0.1 m)² + e_θ² / (0.2 rad)² + |Δa|²/4) · Δt`` (position,
  heading and action-rate terms, each normalised to one at its scale; Δt s makes the sum
  independent of the rate).
* **Episode**: ``duration`` s (truncated); terminated when the position error passes
  ``max_error`` m. ``reset(seed=…)`` draws the start offset uniformly within ±0.1 m and
  ±0.1 rad of the reference's start from the environment's seeded generator.
"""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from ..scenarios import InitialState
from ..vehicle import pioneer3at
from .controllers import frame_error
from .paths import named, speed_limit, time_parametrise
from .plant import Plant

ENV_ID = "skidsteer/SkidSteer-v0"


class SkidSteerEnv(gym.Env):
    """The environment of the module docstring."""

    metadata: dict = {"render_modes": ()}  # noqa: RUF012 (gymnasium reads a class dict)

    def __init__(self, path: str = "lemniscate", model: str = "slip", speed: float = 0.3,
                 duration: float = 20.0, rate: float = 10.0, terrain=None, vehicle=None,
                 max_error: float = 1.0, backend: str = "scipy"):
        self.vehicle = vehicle or pioneer3at()
        self.plant = Plant(self.vehicle, terrain, model=model, backend=backend)
        self.reference = time_parametrise(named(path), self.vehicle, speed, duration)
        self.duration, self.dt, self.max_error = float(duration), 1.0 / rate, float(max_error)
        self.u_max = speed_limit(self.vehicle)
        self.mode = "speed" if model == "unicycle" else "pid"
        self.action_space = spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        self.observation_space = spaces.Box(-np.inf, np.inf, shape=(9,), dtype=np.float32)
        self._x = None
        self._t = 0.0
        self._a = np.zeros(2)

    def _obs(self):
        x = self._x
        r = self.reference.at(self._t)
        ex, ey, eth = frame_error(x[0], x[1], x[2], r.x, r.y, r.yaw)
        if self.plant.model.name == "unicycle":
            u = self._a * self.u_max
            ht = self.vehicle.geometry.track / 2
            vel = ((u[0] + u[1]) / 2, 0.0, (u[1] - u[0]) / (2 * ht))
        else:
            vel = self.plant.body_velocity(np.atleast_2d(x), np.zeros((1, 2)))[0]
        return np.array([ex, ey, math.sin(eth), math.cos(eth), vel[0], vel[1], vel[2], r.v,
                         r.w], dtype=np.float32), (ex, ey, eth)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        r0 = self.reference.at(0.0)
        dx, dy, dth = self.np_random.uniform(-0.1, 0.1, size=3)
        self._x = self.plant.initial_state(InitialState(x=r0.x + dx, y=r0.y + dy,
                                                        heading=r0.yaw + dth))
        self._t = 0.0
        self._a = np.zeros(2)
        obs, _ = self._obs()
        return obs, {}

    def step(self, action):
        a = np.clip(np.asarray(action, float), -1.0, 1.0)
        cmd = a * self.u_max
        t1 = self._t + self.dt
        _, states, _ = self.plant.advance(self._x, cmd, self.mode, self._t, t1, self.dt)
        self._x = states[-1]
        da = a - self._a
        self._a = a
        self._t = t1
        obs, (ex, ey, eth) = self._obs()
        pos = math.hypot(ex, ey)
        reward = -((pos / 0.1) ** 2 + (eth / 0.2) ** 2 + float(da @ da) / 4) * self.dt
        terminated = bool(pos > self.max_error)
        truncated = bool(self._t >= self.duration - 1e-9)
        return obs, float(reward), terminated, truncated, {"position_error_m": pos,
                                                           "time_s": self._t}



if ENV_ID not in gym.registry:
    gym.register(id=ENV_ID, entry_point="skidsteer.control.env:SkidSteerEnv")
