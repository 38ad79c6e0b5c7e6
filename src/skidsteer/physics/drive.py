"""Drive: commanded side torques (schedules) and the torque controller's limits.

A *schedule* maps time (s) to the commanded side torques ``(τ_left, τ_right)`` in N·m; each side
drives its two chained wheels (thesis 1.5). :class:`Hold` instead locks the wheels (brakes on),
:class:`PrescribedSpeed` prescribes the sides' rim speeds (m/s) and :class:`SpeedCommand` asks
the PI wheel-speed controller for them. ``mode`` tells them apart: ``"torque"``, ``"hold"``,
``"speed"`` or ``"pid"``.

The delivered torque is the command clipped to the envelope of a DC motor driven by a current
(torque) controller from a fixed battery voltage (thesis 1.5.1: "by maintaining a constant
torque, the velocity keeps increasing until the saturation limit of the motor"). With ``τ_max``
the side's current-limited torque and ``v₀`` the no-load rim speed, the back-EMF leaves::

    τ_hi(v) = min(τ_max, τ_max (1 − v / v₀))      τ_lo(v) = max(−τ_max, −τ_max (1 + v / v₀))

where ``v`` is the side's wheel rim speed, m/s (under the thesis's no-longitudinal-slip
assumption, the side's longitudinal contact velocity). This is the linear torque–speed line
of a DC motor whose stall torque equals the current limit; it makes the speed plateau depend
on the load (about 0.92 m/s on the flat, lower uphill), as measured. Above ``v₀`` the
envelope turns negative: the motor brakes, as a DC motor at full voltage does.
"""

from __future__ import annotations

import csv
import io
import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..vehicle import ParameterError, read_text
from .friction import smooth_sign

MOTOR_SPEED_BAND = 0.05
"""Wheel speed, rad/s, over which :func:`motor_side_torque` smooths the sign of ``ω`` unless
the caller passes its own band (0.05 rad/s is 5 mm/s of rim speed on the Pioneer 3-AT, half
the preset contact band ε)."""


def envelope_clip(command: float, v: float, tau_max: float, v0: float) -> float:
    """Clip ``command`` to the DC-motor envelope (module docstring); scalars, SI."""
    if v0 == math.inf:
        hi, lo = tau_max, -tau_max
    else:
        hi = min(tau_max, tau_max * (1.0 - v / v0))
        lo = max(-tau_max, -tau_max * (1.0 + v / v0))
    if command > hi:
        return hi
    if command < lo:
        return lo
    return command


def motor_side_torque(command: float, omega: float, motor,
                      band: float = MOTOR_SPEED_BAND) -> tuple[float, float]:
    """Side torque at the wheels (N·m) and current per motor (A) of a current-controlled DC
    drive with gear losses and motor friction.

    Parameters
    ----------
    command : float
        Commanded side torque ``τ*``, N·m.
    omega : float
        Wheel (side) angular speed ``ω``, rad/s; the motors turn at ``G ω``.
    motor : Motor
        The vehicle's ``[motor]`` table (:class:`skidsteer.vehicle.Motor`).
    band : float
        Wheel speed, rad/s, over which the sign of ``ω`` is smoothed for the motor friction and
        for the direction of power through the gears (:func:`skidsteer.physics.friction.smooth_sign`,
        exact beyond ``band``). The slip model passes its contact band ``ε / r``; the default
        :data:`MOTOR_SPEED_BAND` is used otherwise. With ``η = 1`` and no friction the result
        does not depend on it.

    Returns
    -------
    (float, float)
        The side torque the drive applies to its wheels (N·m, friction and gear losses
        included) and the current in each of the side's ``n`` motors (A).

    Notes
    -----
    Electrical part (as before): the controller converts the command to a current with the
    nominal constants, ``i* = τ*/(n Kt G)`` (thesis 1.5.1: "the input is torque (current)"; it
    knows no losses), clamped to ``±i_max``; the voltage ``|u| ≤ V`` can only drive
    ``i = (u − Kt G ω)/R``, so the current is further clipped to ``[(−V − e)/R, (V − e)/R]``
    with back-EMF ``e = Kt G ω`` (SI: back-EMF constant = ``Kt``). Winding inductance is
    neglected (its L/R time constant is milliseconds).

    Mechanical part: each motor's shaft carries ``Kt i`` less a Coulomb friction torque
    ``τ_f σ(ω)`` (brushes and bearings, opposing the rotation), so the gear input, reflected to
    the wheel, is ``τ_g = n G (Kt i − τ_f σ(ω))``. The gears pass it with efficiency ``η`` in the
    direction the power flows (the lossy gear of Pelchen, Schweiger & Otter, "Modeling and
    simulating the efficiency of gearboxes and of planetary gearboxes", 2nd Modelica
    Conference, 2002, with one mesh efficiency for both directions)::

        τ = η τ_g        when τ_g ω > 0  (the motor drives the wheel)
        τ = τ_g / η      when τ_g ω < 0  (the wheel back-drives the motor: braking)

    written as ``τ = τ_g η^(sign(τ_g) σ(ω))``, continuous in ``τ_g`` and, through the smoothed
    ``σ``, in ``ω``. The gear loss ``τ_g ω (1 − η^(sign(τ_g) σ(ω)))`` and the friction loss
    ``n G τ_f σ(ω) ω`` are never negative, so neither does positive work. At standstill
    (``|ω| ≪ band``) the factor is 1: the smoothing band, like the contact's, is numerical.

    On the voltage limit, for ``ω`` beyond the band, the torque is the straight line
    ``η (τ_s − n G τ_f) (1 − ω/ω₀')`` with stall torque ``τ_s = n Kt G V/R`` and
    ``ω₀' = (V/(Kt G)) (1 − n G τ_f/τ_s)``: a lossy drive and a lossless one with a smaller
    stall torque and no-load speed give the same speed plateaus, which is why the measured
    runs determine only those two combinations (:mod:`skidsteer.workflows.calibrate`).
    """
    n = motor.motors_per_side
    ktg = motor.torque_constant * motor.gear_ratio
    i = command / (n * ktg)
    i = min(max(i, -motor.current_limit), motor.current_limit)
    e = ktg * omega
    hi = (motor.battery_voltage - e) / motor.winding_resistance
    lo = (-motor.battery_voltage - e) / motor.winding_resistance
    i = min(max(i, lo), hi)
    s = smooth_sign(omega, band)
    tau_gear = n * motor.gear_ratio * (motor.torque_constant * i - motor.friction_torque * s)
    flow = s if tau_gear >= 0.0 else -s  # +1 motor drives the wheel, −1 wheel drives motor
    return tau_gear * motor.gear_efficiency ** flow, i


def pi_speed_torque(target: float, integral: float, omega: float, wheel_radius: float,
                    motor, band: float = MOTOR_SPEED_BAND) -> tuple[float, float, float]:
    """One side's PI wheel-speed controller acting through :func:`motor_side_torque`.

    The controller (Yu et al. 2010; gains ``motor.speed_kp`` N·m per m/s, ``motor.speed_ki``
    N·m per m) works on the rim-speed error ``e = target − ω r`` (m/s) and asks for the torque
    ``τ* = kp e + ki I``, where ``I`` (m) is the controller's integral state; the motor model
    delivers ``τ`` (N·m) and the current ``i`` (A, per motor). The integral's rate is
    ``İ = e + (τ − τ*)/kp``: back-calculation anti-windup (Åström & Hägglund, "Advanced PID
    Control", 2006, 3.5) with the tracking time equal to the integral time ``kp/ki``, so while
    the motor saturates the integral is pulled back instead of winding up; continuous, unlike
    conditional integration, so a stiff solver sees no switching. With ``kp = 0`` it is a pure
    integrator, ``İ = e``.

    Parameters
    ----------
    target : commanded rim speed, m/s. integral : ``I``, m. omega : wheel speed, rad/s.
    wheel_radius : ``r``, m. motor : :class:`skidsteer.vehicle.Motor`. band : as
    :func:`motor_side_torque`.

    Returns
    -------
    tuple[float, float, float]
        ``(τ, i, İ)``: side torque N·m, motor current A, integral rate m/s. Pure.
    """
    err = target - omega * wheel_radius
    wanted = motor.speed_kp * err + motor.speed_ki * integral
    tau, i = motor_side_torque(wanted, omega, motor, band)
    rate = err + (tau - wanted) / motor.speed_kp if motor.speed_kp > 0 else err
    return tau, i, rate


def _real(v) -> bool:
    """``v`` is a real number: an int or float of Python or numpy, not a bool, not complex."""
    return not isinstance(v, (bool, np.bool_)) and isinstance(
        v, (int, float, np.integer, np.floating))  # real: np.number has complex


def _finite(v) -> bool:
    """A real ``v`` of finite float value; a Python int past the float range (float()
    overflows) is not."""
    try:
        return math.isfinite(v)
    except OverflowError:
        return False


def _check_finite(values, what: str) -> None:
    if isinstance(values, (str, bytes)) or not hasattr(values, "__len__"):
        raise ParameterError(f"{what} = {values!r}: must be a list of numbers")
    for i, v in enumerate(values):
        if not _real(v):
            raise ParameterError(f"{what}[{i}] = {v!r}: must be a number")
    for i, v in enumerate(values):
        if not _finite(v):
            raise ParameterError(f"{what}[{i}] = {_short(v)}: must be a finite number")


def _short(v) -> str:
    """A non-finite real ``v`` as a message shows it: ``nan``, ``inf``, ``-inf``, or an int past
    the float range by its size (its repr can be thousands of digits long)."""
    if isinstance(v, int) and not isinstance(v, bool) and not _finite(v):
        return f"an integer of {v.bit_length()} bits"
    return str(float(v))


@dataclass(frozen=True)
class ConstantTorque:
    """Constant side torques, N·m."""

    left: float
    right: float
    locked = False
    mode = "torque"

    def __post_init__(self) -> None:
        for side in ("left", "right"):
            v = getattr(self, side)
            if not (_real(v) and _finite(v)):
                raise ParameterError(f"inputs.{side} = {_short(v)} N·m: must be a finite number")

    @property
    def breakpoints(self) -> tuple[float, ...]:
        return ()

    def __call__(self, t: float) -> tuple[float, float]:
        return (self.left, self.right)

    def describe(self) -> str:
        return f"constant torque left {self.left:g} N·m, right {self.right:g} N·m"


@dataclass(frozen=True)
class PiecewiseTorque:
    """Piecewise-constant side torques: ``left[k], right[k]`` hold from ``times[k]`` until
    ``times[k+1]`` (the last value holds on). ``times[0]`` must be 0 s."""

    times: tuple[float, ...]
    left: tuple[float, ...]
    right: tuple[float, ...]
    locked = False
    mode = "torque"

    def __post_init__(self) -> None:
        for name in ("times", "left", "right"):
            v = getattr(self, name)
            if isinstance(v, (str, bytes)) or not hasattr(v, "__len__"):
                raise ParameterError(f"inputs.{name} = {v!r}: must be a list of numbers")
        n = len(self.times)
        if n == 0:
            raise ParameterError("inputs.times: must hold at least one time")
        for name in ("left", "right"):
            if len(getattr(self, name)) != n:
                raise ParameterError(
                    f"inputs.{name}: has {len(getattr(self, name))} values, times has {n}")
        _check_finite(self.times, "inputs.times")
        _check_finite(self.left, "inputs.left")
        _check_finite(self.right, "inputs.right")
        if self.times[0] != 0:
            raise ParameterError(f"inputs.times[0] = {self.times[0]} s: must be 0")
        if any(b <= a for a, b in zip(self.times, self.times[1:])):
            raise ParameterError("inputs.times: must be strictly increasing")

    @property
    def breakpoints(self) -> tuple[float, ...]:
        return tuple(self.times[1:])

    def __call__(self, t: float) -> tuple[float, float]:
        k = int(np.searchsorted(self.times, t, side="right")) - 1
        k = max(k, 0)
        return (self.left[k], self.right[k])

    def describe(self) -> str:
        return f"piecewise torque, {len(self.times)} segments"


@dataclass(frozen=True)
class SampledTorque:
    """Side torques sampled in time, linearly interpolated, held after the last sample."""

    times: np.ndarray
    left: np.ndarray
    right: np.ndarray
    source: str = ""
    locked = False
    mode = "torque"

    def __post_init__(self) -> None:
        where = f"inputs ({self.source})" if self.source else "inputs"
        if len(self.times) < 1:
            raise ParameterError(f"{where}: no samples")
        _check_finite(self.times, f"{where}.t")
        _check_finite(self.left, f"{where}.tau_left")
        _check_finite(self.right, f"{where}.tau_right")
        if np.any(np.diff(self.times) <= 0):
            raise ParameterError(f"{where}.t: times must be strictly increasing")

    @property
    def breakpoints(self) -> tuple[float, ...]:
        return ()

    def __call__(self, t: float) -> tuple[float, float]:
        return (float(np.interp(t, self.times, self.left)),
                float(np.interp(t, self.times, self.right)))

    def describe(self) -> str:
        return f"sampled torque, {len(self.times)} samples {self.source}".strip()


def read_torque_csv(path: str | os.PathLike) -> SampledTorque:
    """Read a CSV with header ``t,tau_left,tau_right`` (s, N·m, N·m)."""
    p = Path(path)
    reader = csv.DictReader(io.StringIO(read_text(p, "torque CSV"), newline=""))
    need = ["t", "tau_left", "tau_right"]
    if reader.fieldnames is None or any(c not in reader.fieldnames for c in need):
        raise ParameterError(
            f"torque CSV {str(p)!r}: header must have columns {need}, got {reader.fieldnames}")
    rows = list(reader)
    cols = {c: [] for c in need}
    for i, row in enumerate(rows, start=2):
        for c in need:
            try:
                cols[c].append(float(row[c]))
            except (TypeError, ValueError):
                raise ParameterError(
                    f"torque CSV {str(p)!r} line {i}: {c} = {row[c]!r} is not a number") from None
    return SampledTorque(np.array(cols["t"]), np.array(cols["tau_left"]),
                         np.array(cols["tau_right"]), source=str(p))


@dataclass(frozen=True)
class Hold:
    """Wheels locked (brakes on, no drive torque): the tyres can only slide."""

    locked = True
    mode = "hold"

    @property
    def breakpoints(self) -> tuple[float, ...]:
        return ()

    def __call__(self, t: float) -> tuple[float, float]:
        return (0.0, 0.0)

    def describe(self) -> str:
        return "wheels held (locked)"


@dataclass(frozen=True)
class PrescribedSpeed(PiecewiseTorque):
    """Prescribed wheel rim speeds per side, m/s (``ω r``), piecewise constant: ``left[k],
    right[k]`` from ``times[k]`` on. This is how the thesis drove its ADAMS model (4.2): an
    ideal speed source, the torque being whatever the wheels need, without motor limits."""

    mode = "speed"

    @classmethod
    def constant(cls, left: float, right: float) -> PrescribedSpeed:
        return cls((0.0,), (left,), (right,))

    def describe(self) -> str:
        if len(self.times) == 1:
            return f"prescribed rim speed left {self.left[0]:g} m/s, right {self.right[0]:g} m/s"
        return f"prescribed rim speed, {len(self.times)} segments"


@dataclass(frozen=True)
class SpeedCommand(PrescribedSpeed):
    """Commanded wheel rim speeds per side, m/s, tracked by the robot's own PI wheel-speed
    controller through the motors and their limits (the robot's normal mode; Yu et al. 2010)."""

    mode = "pid"

    def describe(self) -> str:
        return "PI speed control: " + PrescribedSpeed.describe(self)


Schedule = ConstantTorque | PiecewiseTorque | SampledTorque | Hold | PrescribedSpeed | SpeedCommand
