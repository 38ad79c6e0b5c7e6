"""The dig-in of the slip model (``[contact] dig_length`` L, :func:`skidsteer.physics.contact.dig_rate`
and :func:`skidsteer.physics.contact.dug_in_lateral`): each side's state ``z`` relaxes towards its
slip ratio, ``ż = (|σ|(1 − z) − (|g| + v_min) z)/L``, and its contacts' lateral coefficient
is ``µ_y/(1 − z)``.

Checked here from those equations, not from the code: the rate at any state, side by side;
the lateral coefficient (a dug-in robot feels what a robot with the raised ``µ_y`` feels); no
effect at all without it; a spin in place at constant rim speeds that stops turning as the
sides dig in, with ``z`` at its steady value; the compiled backend against scipy; the
history estimate of the replay (:func:`skidsteer.logs.replay.dig_history`) against its closed
form; bad values refused by name.
"""

import math
from pathlib import Path

import numpy as np
import pytest

import skidsteer as ss
from skidsteer.logs import DriveLog
from skidsteer.logs.replay import dig_history
from skidsteer.models import slip
from skidsteer.physics.contact import DIG_MIN_SPEED, MODE_CODES

SPEED = MODE_CODES["speed"]


def dug(v, length):
    return v.with_changes(**{"contact.dig_length": length})


def state(v, vx, vy, wz, ul, ur, zl=0.0, zr=0.0):
    r = v.geometry.wheel_radius
    return np.array([0.0, 0.0, 0.0, vx, vy, wz, ul / r, ur / r, 0.0, 0.0, zl, zr])


@pytest.mark.parametrize("body,rims,digs", [
    ((0.1, 0.02, 0.3), (-0.3, 0.35), (0.2, 0.6)),      # spinning, one side deeper
    ((0.3, 0.0, 0.05), (0.3, 0.32), (0.0, 0.0)),       # nearly rolling, fresh ground
    ((-0.2, 0.01, -0.4), (-0.5, 0.1), (0.9, 0.1)),     # reversing
])
def test_dig_rate_is_the_relaxation_toward_the_slip_ratio(p3at, body, rims, digs):
    """``ż`` on each side from the side's own slip ``σ = v_x ∓ ω t/2 − u`` and ground speed
    ``g = v_x ∓ ω t/2`` (round-off only: 1e-12)."""
    length = 0.4
    v = dug(p3at, length)
    p = slip.params(v, ss.FLAT)
    dy, _ = slip.rhs(state(v, *body, *rims, *digs), *rims, SPEED, p)
    vx, _, wz = body
    ht = v.geometry.track / 2
    for k, (sign, u, z) in enumerate(zip((-1, 1), rims, digs)):
        g = vx + sign * wz * ht
        sigma = g - u
        want = (abs(sigma) * (1 - z) - (abs(g) + DIG_MIN_SPEED) * z) / length
        assert dy[10 + k] == pytest.approx(want, rel=1e-12, abs=1e-12)


def test_a_dug_in_robot_feels_the_raised_lateral_friction(p3at):
    """Both sides at ``z``: the body's accelerations and the wheel torques are those of the
    robot without a dig-in whose ``µ_y`` is ``µ_y/(1 − z)`` (a sliding state, so neither
    sticks; round-off only)."""
    z = 0.6
    muy = p3at.contact.lateral_friction_coefficient
    raised = p3at.with_changes(**{"contact.lateral_friction_coefficient": muy / (1 - z)})
    rims = (-0.3, 0.3)
    ref, ref_out = slip.rhs(state(raised, 0.0, 0.01, 0.4, *rims), *rims, SPEED,
                            slip.params(raised, ss.FLAT))
    v = dug(p3at, 0.5)
    got, got_out = slip.rhs(state(v, 0.0, 0.01, 0.4, *rims, z, z), *rims, SPEED,
                            slip.params(v, ss.FLAT))
    np.testing.assert_allclose(got[3:6], ref[3:6], rtol=1e-12)
    names = slip.output_names
    for n in ("tau_left", "tau_right", "Fy1", "Fy4"):
        assert got_out[names.index(n)] == pytest.approx(ref_out[names.index(n)], rel=1e-12)
    # and the dig-in did raise it: the yaw acceleration differs from the fresh robot's
    fresh, _ = slip.rhs(state(v, 0.0, 0.01, 0.4, *rims), *rims, SPEED,
                       slip.params(v, ss.FLAT))
    assert abs(got[5] - fresh[5]) > 0.1 * abs(fresh[5])


def test_without_a_dig_length_the_states_neither_move_nor_matter(p3at):
    """L = 0 (the default): ``ż = 0``, and whatever the z states hold the body feels the same."""
    p = slip.params(p3at, ss.FLAT)
    rims = (-0.3, 0.35)
    a, _ = slip.rhs(state(p3at, 0.1, 0.02, 0.3, *rims), *rims, SPEED, p)
    b, _ = slip.rhs(state(p3at, 0.1, 0.02, 0.3, *rims, 0.7, 0.4), *rims, SPEED, p)
    assert tuple(a) == tuple(b) and (a[10], a[11]) == (0.0, 0.0)


def test_a_spin_in_place_slows_down_as_the_sides_dig_in(p3at):
    """Rims at ∓0.3 m/s for 30 s: without a dig-in the robot spins at one yaw rate; with
    L = 0.3 m it starts the same and slows down (each side slips about 0.3 m/s, so it digs
    in over about 1 s; the slower spin then lets it dig deeper, a slower approach). Once
    settled, each z is at its steady value ``|σ|/(|σ| + |g| + v_min)`` (within 1e-3)."""
    kw = {"inputs": ss.PrescribedSpeed.constant(-0.3, 0.3), "duration": 30.0, "model": "slip",
          "method": "LSODA", "output_dt": 0.1}
    ref = ss.simulate(p3at, **kw)
    got = ss.simulate(dug(p3at, 0.3), **kw)
    w0 = ref.velocity[-1, 2]
    assert w0 > 0.3 and abs(ref.velocity[5, 2] - w0) < 1e-3 * w0  # steady from 0.5 s
    assert got.velocity[1, 2] > 0.5 * w0      # fresh ground at first: it turns
    # dug in: less than half as fast (at L = 0 it would not slow at all). Not to a stop:
    # the sides' own ground speed ω t/2 keeps each z below 1, so the steady spin is slower,
    # not zero; the steady z is checked next
    assert abs(got.velocity[-1, 2]) < 0.5 * w0
    ht = p3at.geometry.track / 2
    vx, wz = got.velocity[-1, 0], got.velocity[-1, 2]
    # settled: z moved less than 1e-4 over the last second, so ż L/(|σ| + |g|) < 1e-4 and the
    # steady relation below holds far inside its 1e-3
    assert np.abs(got.states[-1, 10:12] - got.states[-11, 10:12]).max() < 1e-4
    for side, sign, u in (("dig_left", -1, -0.3), ("dig_right", 1, 0.3)):
        g = vx + sign * wz * ht
        want = abs(g - u) / (abs(g - u) + abs(g) + DIG_MIN_SPEED)
        assert got.state(side)[-1] == pytest.approx(want, abs=1e-3)


def test_compiled_and_scipy_agree_with_the_dig_in(p3at):
    """Compiled ROS34PW2 against scipy's LSODA on a turn then a spin with a dig-in and a tread
    lag: two stiff methods' errors at rtol 1e-6 over 3 s, 1e-5 m, 1e-5 rad/s and 1e-5 in z
    (the tests/test_tread_lag.py bounds)."""
    pytest.importorskip("numba")
    kw = {"inputs": ss.PrescribedSpeed((0.0, 1.0), (0.3, -0.3), (0.4, 0.3)), "duration": 3.0,
          "model": "slip"}
    v = dug(p3at, 0.3).with_changes(**{"contact.tread_lag": 0.2})
    ref = ss.simulate(v, **kw, method="LSODA")
    got = ss.simulate(v, **kw, method="ROS", backend="compiled")
    assert np.hypot(*(got.plane_xy[-1] - ref.plane_xy[-1])) < 1e-5
    np.testing.assert_allclose(got.velocity[-1], ref.velocity[-1], atol=1e-5)
    for side in ("dig_left", "dig_right"):
        assert got.state(side)[-1] > 0.1  # it did dig in, so the comparison means something
        assert got.state(side)[-1] == pytest.approx(ref.state(side)[-1], abs=1e-5)


def test_replay_history_is_the_closed_form_of_a_logged_spin():
    """A log spinning in place (rims ∓u, gyro 0: the robot does not turn): each side's slip
    is u and its ground speed 0, so ``z(t) = z∞ (1 − e^(−(u + v_min) t/L))`` with
    ``z∞ = u/(u + v_min)`` (round-off only)."""
    v = dug(ss.load(Path(ss.__file__).parent / "data" / "husky_a200.toml"), 0.5)
    u, dt, n = 0.3, 0.15625, 20
    t = dt * np.arange(n)
    log = DriveLog(t=t, wheel_left=np.full(n, -u), wheel_right=np.full(n, u),
                   wz=np.zeros(n), name="spin")
    zl, zr = dig_history(v, log)
    want = u / (u + DIG_MIN_SPEED) * (1 - math.exp(-(u + DIG_MIN_SPEED) * t[-1] / 0.5))
    assert zl == pytest.approx(want, rel=1e-12) and zr == pytest.approx(want, rel=1e-12)
    assert dig_history(dug(v, 0.0), log) == (0.0, 0.0)


def test_replay_history_is_the_interval_by_interval_recurrence():
    """On a log with changing rim speeds and gyro, dig_history's sum equals stepping the
    exact interval solution ``z ← z∞ + (z − z∞) e^(−s Δt/L)`` tick by tick (the two differ
    in the order of round-off only: 1e-12)."""
    v = dug(ss.load(Path(ss.__file__).parent / "data" / "husky_a200.toml"), 0.25)
    rng = np.random.default_rng(5)
    n = 400
    t = np.cumsum(rng.uniform(0.1, 0.2, n))
    log = DriveLog(t=t, wheel_left=rng.uniform(-0.6, 0.6, n),
                   wheel_right=rng.uniform(-0.6, 0.6, n), wz=rng.normal(0, 0.5, n),
                   name="random")
    ht = v.geometry.track / 2
    vbar = 0.5 * (log.wheel_left + log.wheel_right)
    want = []
    for u, sign in ((log.wheel_left, -1.0), (log.wheel_right, 1.0)):
        z = 0.0
        for k in range(1, n):
            g = vbar[k] + sign * ht * log.wz[k]
            a = abs(g - u[k])
            s = a + abs(g) + DIG_MIN_SPEED
            z = a / s + (z - a / s) * math.exp(-s * (t[k] - t[k - 1]) / 0.25)
        want.append(z)
    got = dig_history(v, log)
    assert 0.05 < min(want)  # a history that dug in: the comparison means something
    assert got == pytest.approx(tuple(want), rel=1e-12, abs=1e-15)


def test_bad_dig_values_are_refused_by_name(p3at):
    with pytest.raises(ss.ParameterError, match=r"contact\.dig_length.*-0\.1"):
        dug(p3at, -0.1)
    with pytest.raises(ss.ParameterError, match=r"initial\.dig_left = 1\.0"):
        ss.InitialState(dig_left=1.0)
