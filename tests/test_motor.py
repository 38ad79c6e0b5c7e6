"""The DC drive with gear efficiency and motor friction (skidsteer.physics.drive.motor_side_torque)."""

import dataclasses

import numpy as np
import pytest

from skidsteer.physics.drive import motor_side_torque

BAND = 0.05  # rad/s, the smoothing band passed to every call below


@pytest.fixture
def lossy(p3at):
    return dataclasses.replace(p3at.motor, gear_efficiency=0.8, friction_torque=0.004)


def lossless_reference(command, omega, mo):
    """The drive without losses, written out independently: torque n Kt G i with the current
    clamped by the controller and by the voltage."""
    n, ktg = mo.motors_per_side, mo.torque_constant * mo.gear_ratio
    i = np.clip(command / (n * ktg), -mo.current_limit, mo.current_limit)
    i = np.clip(i, (-mo.battery_voltage - ktg * omega) / mo.winding_resistance,
                (mo.battery_voltage - ktg * omega) / mo.winding_resistance)
    return n * ktg * i, i


@pytest.mark.parametrize("command,omega", [(3.0, 0.0), (3.0, 5.0), (20.0, 2.0), (-20.0, 2.0),
                                           (8.0, 9.5), (-4.0, -3.0), (0.5, 0.01),
                                           (-20.0, -9.5), (-8.0, -9.5)])  # reverse voltage line
def test_lossless_drive_is_the_plain_dc_motor(p3at, command, omega):
    mo = p3at.motor
    assert (mo.gear_efficiency, mo.friction_torque) == (1.0, 0.0)  # the preset is lossless
    tau, i = motor_side_torque(command, omega, mo, band=BAND)
    ref_tau, ref_i = lossless_reference(command, omega, mo)
    assert tau == pytest.approx(ref_tau, rel=1e-12, abs=1e-12)
    assert i == pytest.approx(ref_i, rel=1e-12, abs=1e-12)


def test_driving_loses_eta_and_friction_back_driving_needs_more(lossy):
    mo = lossy
    nG = mo.motors_per_side * mo.gear_ratio
    omega = 3.0  # rad/s, well beyond the band, below the no-load speed
    # driving: a moderate command passes the current limits; the wheel gets η (τ* − n G τ_f)
    tau, _ = motor_side_torque(2.0, omega, mo, band=BAND)
    assert tau == pytest.approx(0.8 * (2.0 - nG * 0.004), rel=1e-12)
    # a gear torque under 1 N·m drives the wheel all the same (the direction of power flow
    # is the sign of τ_g ω, whatever its size)
    tau, _ = motor_side_torque(0.6, omega, mo, band=BAND)
    assert 0.0 < 0.6 - nG * 0.004 < 1.0
    assert tau == pytest.approx(0.8 * (0.6 - nG * 0.004), rel=1e-12)
    # back-driving (braking while rolling forward): the wheel must supply (|τ*| + n G τ_f)/η
    tau, _ = motor_side_torque(-2.0, omega, mo, band=BAND)
    assert tau == pytest.approx((-2.0 - nG * 0.004) / 0.8, rel=1e-12)


def test_drive_never_returns_more_power_than_the_motor_makes(lossy):
    """Gear and friction losses are never negative: the wheel's power τ ω never exceeds the
    motors' electromagnetic power n Kt i G ω, on a grid that crosses zero speed and zero
    torque, inside the smoothing band too."""
    mo = lossy
    nktg = mo.motors_per_side * mo.torque_constant * mo.gear_ratio
    for command in np.linspace(-12, 12, 25):
        for omega in np.concatenate([np.linspace(-12, 12, 49), np.linspace(-BAND, BAND, 21)]):
            tau, i = motor_side_torque(float(command), float(omega), mo, band=BAND)
            # 1e-12: round-off of products of order 10 N·m × 10 rad/s
            assert tau * omega <= nktg * i * omega + 1e-12


def test_voltage_limited_torque_is_a_lossless_line_with_smaller_constants(lossy):
    """The docstring's claim: on the voltage limit, beyond the band, the lossy drive delivers
    η (τ_s − n G τ_f)(1 − ω/ω₀'), ω₀' = ω₀ (1 − n G τ_f/τ_s): a straight line, so the speed
    plateaus cannot tell η and τ_f from a smaller stall torque and no-load speed."""
    mo = lossy
    n, G, kt = mo.motors_per_side, mo.gear_ratio, mo.torque_constant
    tau_s = n * kt * G * mo.battery_voltage / mo.winding_resistance
    w0 = mo.battery_voltage / (kt * G)
    w0_eff = w0 * (1 - n * G * mo.friction_torque / tau_s)
    # a command far above the line and a current limit out of the way: the voltage limits
    unlimited = dataclasses.replace(mo, current_limit=float("inf"))
    for omega in (0.5, 2.0, 5.0, 8.0):
        tau, _ = motor_side_torque(1e3, omega, unlimited, band=BAND)
        line = 0.8 * (tau_s - n * G * mo.friction_torque) * (1 - omega / w0_eff)
        assert tau == pytest.approx(line, rel=1e-12)


def test_lossy_torque_is_continuous_through_zero_speed_and_zero_torque(lossy):
    # continuity (the integrator sees no jump): a step of 1e-9 rad/s or 1e-9 N·m moves the
    # torque by at most a few times 1e-9 × the band slope n G τ_f · 1.5/band
    for command in (-3.0, -0.1, 0.1, 3.0):
        a, _ = motor_side_torque(command, -1e-9, lossy, band=BAND)
        b, _ = motor_side_torque(command, 1e-9, lossy, band=BAND)
        assert abs(a - b) < 1e-6
    nG = lossy.motors_per_side * lossy.gear_ratio
    omega = 3.0
    zero = nG * lossy.friction_torque  # the command at which the gear torque is zero
    a, _ = motor_side_torque(zero - 1e-9, omega, lossy, band=BAND)
    b, _ = motor_side_torque(zero + 1e-9, omega, lossy, band=BAND)
    assert abs(a) < 1e-8 and abs(b) < 1e-8
