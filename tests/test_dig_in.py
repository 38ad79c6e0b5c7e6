"""The dig-in of the slip model (``[contact] dig_length`` L,
:func:`skidsteer.physics.contact.dig_rate` and :func:`skidsteer.physics.contact.dug_in_lateral`):
each side's state ``z`` relaxes towards its slip ratio,
``ż = (|σ|(1 − z) − (|g| + min(|σ|, v_min)) z)/L``, and its contacts' lateral coefficient
is ``µ_y/(1 − z)`` up to Rankine's passive limit ``µ_y K_p``.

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
    ((0.3, 0.0, 0.05), (0.29, 0.3), (0.4, 0.7)),       # slips under v_min, dug in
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
        want = (abs(sigma) * (1 - z) - (abs(g) + min(abs(sigma), DIG_MIN_SPEED)) * z) / length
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
        want = abs(g - u) / (abs(g - u) + abs(g) + min(abs(g - u), DIG_MIN_SPEED))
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
            s = a + abs(g) + min(a, DIG_MIN_SPEED)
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


def _rankine_limit(muy):
    """µ_y K_p, K_p = tan²(45° + φ/2) at φ = atan µ_y (Rankine's passive coefficient), written
    out here from the textbook form, not taken from the code."""
    phi = math.degrees(math.atan(muy))
    return muy * math.tan(math.radians(45.0 + phi / 2)) ** 2


@pytest.mark.parametrize("rims", [(0.0, 0.0), (0.2, 0.2)])
def test_a_rut_does_not_heal_while_the_side_neither_slips_nor_travels(p3at, rims):
    """Standing still on dug-in sides (rims and body at rest: σ = g = 0), ż is exactly 0, and
    a 5 s hold keeps each z to round-off (before, ż = −v_min z/L: z fell by e^(−v_min t/L),
    0.6 → 0.51 in 5 s at L = 0.3). Rolling without slip (σ = 0, g ≠ 0) it climbs out at
    ż = −|g| z/L."""
    v = dug(p3at, 0.3)
    p = slip.params(v, ss.FLAT)
    vx = rims[0]
    dy, _ = slip.rhs(state(v, vx, 0.0, 0.0, *rims, 0.6, 0.2), *rims, SPEED, p)
    want = (-abs(vx) * 0.6 / 0.3, -abs(vx) * 0.2 / 0.3)
    assert (dy[10], dy[11]) == pytest.approx(want, abs=1e-12)
    if rims == (0.0, 0.0):
        tr = ss.simulate(v, inputs=ss.Hold(), duration=5.0, model="slip",
                         initial=ss.InitialState(dig_left=0.6, dig_right=0.2))
        assert tr.state("dig_left")[-1] == pytest.approx(0.6, abs=1e-9)
        assert tr.state("dig_right")[-1] == pytest.approx(0.2, abs=1e-9)


@pytest.mark.parametrize("z", [0.5, 0.67, 0.7, 0.97, 1.0, 1.3])
def test_the_dug_in_lateral_coefficient_stops_at_rankines_passive_limit(p3at, z):
    """``min(µ_y/(1 − z), µ_y K_p)``: below ``z = 1 − 1/K_p`` (0.673 for µ_y = 0.58775) the
    rut's coefficient, above it, and past z = 1 where a step may overshoot, the passive
    limit, never negative or infinite (round-off only)."""
    from skidsteer.physics.contact import dug_in_lateral
    v = dug(p3at, 0.3)
    p = slip.params(v, ss.FLAT)
    muy = v.contact.lateral_friction_coefficient
    limit = _rankine_limit(muy)
    want = muy / (1 - z) if z < 1 and muy / (1 - z) < limit else limit
    assert dug_in_lateral(z, p) == pytest.approx(want, rel=1e-12)
    assert dug_in_lateral(z, p) <= limit * (1 + 1e-12)


def test_left_and_right_dig_in_act_on_their_own_side(p3at):
    """Sides dug in unequally (z_L 0.2, z_R 0.6), the robot sliding sideways at 0.5 m/s (every
    contact's slip purely lateral, past ε): each contact's force per newton of load is the
    anisotropic law's at its own side's coefficient, µ_y/(1 − z_side) — the left one 0.73,
    the right one 1.47 (friction.anisotropic called directly); the mirrored state (y ↦ −y:
    vy, digs swapped) gives the mirrored forces and accelerations (round-off only)."""
    from skidsteer.physics.friction import anisotropic
    v = dug(p3at, 0.3)
    p = slip.params(v, ss.FLAT)
    names = slip.output_names
    mu, muy = v.tyre.friction_coefficient, v.contact.lateral_friction_coefficient
    dy, out = slip.rhs(state(v, 0.0, 0.5, 0.0, 0.0, 0.0, 0.2, 0.6), 0.0, 0.0, SPEED, p)
    for wheel, z in ((1, 0.2), (2, 0.6), (3, 0.2), (4, 0.6)):
        n = out[names.index(f"N{wheel}")]
        fy = out[names.index(f"Fy{wheel}")]
        want = anisotropic(0.0, 0.5, 1.0, mu, muy / (1 - z), p.eps)[1]
        assert fy / n == pytest.approx(want, rel=1e-12)
    per_n = [out[names.index(f"Fy{i}")] / out[names.index(f"N{i}")] for i in (1, 2)]
    assert per_n[1] < 1.5 * per_n[0] < 0  # the deeper side: twice the coefficient
    dm, om = slip.rhs(state(v, 0.0, -0.5, 0.0, 0.0, 0.0, 0.6, 0.2), 0.0, 0.0, SPEED, p)
    assert dm[3] == pytest.approx(dy[3], rel=1e-12, abs=1e-12)
    assert dm[4] == pytest.approx(-dy[4], rel=1e-12)
    assert dm[5] == pytest.approx(-dy[5], rel=1e-12, abs=1e-12)
    for a, b in (("Fy1", "Fy2"), ("Fy3", "Fy4"), ("N1", "N2"), ("N3", "N4")):
        sign = -1.0 if a.startswith("F") else 1.0
        assert om[names.index(a)] == pytest.approx(sign * out[names.index(b)], rel=1e-12)
