"""The tread lag of the slip model (``[contact] tread_lag``, :func:`skidsteer.physics.contact.
tread_relaxation`): with the rim speeds prescribed, each side's tread speed on the ground
``u`` follows its rim speed ``u*`` as ``u̇ = (u* − u)/τ``; the contact sees ``u``.

Closed forms checked here (not taken from the code):

* the rate itself, ``ω̇ = (u* − ω r)/(τ r)`` for the ω state (rad/s²), at any body state;
* with the tread at the rim speed, the body feels exactly what it feels without the lag
  (the contact sees ``u``, and ``u = u*``);
* a step of the rim speed from rest reaches the tread as ``u*(1 − e^(−t/τ))``: the time
  constant is τ;
* the steady state of a turn is the one without the lag (the lag moves transients only).
"""

import math

import numpy as np
import pytest

import skidsteer as ss
from skidsteer.models import slip
from skidsteer.physics.contact import MODE_CODES

SPEED = MODE_CODES["speed"]


def lagged(v, tau):
    return v.with_changes(**{"contact.tread_lag": tau})


def state(v, vx, vy, wz, ul, ur):
    r = v.geometry.wheel_radius
    return np.array([0.0, 0.0, 0.0, vx, vy, wz, ul / r, ur / r, 0.0, 0.0, 0.0, 0.0])


@pytest.mark.parametrize("body,rims,cmds", [
    ((0.3, 0.02, 0.4), (0.25, 0.35), (0.1, 0.5)),      # sliding, turning
    ((0.3, 0.0, 0.0), (0.3, 0.3), (0.3, 0.3)),          # rolling straight at the rim speed
    ((0.0, 0.0, 0.0), (0.0, 0.0), (0.4, -0.4)),         # at rest, spin commanded
])
def test_tread_rate_is_the_lag_toward_the_rim_speed(p3at, body, rims, cmds):
    """``ω̇ = (u* − ω r)/(τ r)`` on each side (round-off only: 1e-12 relative)."""
    tau = 0.15
    v = lagged(p3at, tau)
    p = slip.params(v, ss.FLAT)
    r = v.geometry.wheel_radius
    dy, _ = slip.rhs(state(v, *body, *rims), *cmds, SPEED, p)
    for k, (u, c) in enumerate(zip(rims, cmds)):
        assert dy[6 + k] == pytest.approx((c - u) / (tau * r), rel=1e-12, abs=1e-12)


def test_without_the_lag_the_rims_are_prescribed_and_the_states_do_not_move(p3at):
    """τ = 0: the contact sees the command, whatever the ω states hold, and ω̇ = 0."""
    p = slip.params(p3at, ss.FLAT)
    a, _ = slip.rhs(state(p3at, 0.3, 0.02, 0.4, 0.25, 0.35), 0.1, 0.5, SPEED, p)
    b, _ = slip.rhs(state(p3at, 0.3, 0.02, 0.4, 0.9, -0.9), 0.1, 0.5, SPEED, p)
    assert a[3:6] == b[3:6]
    assert tuple(a[6:8]) == (0.0, 0.0)


def test_the_contact_sees_the_tread_not_the_rim(p3at):
    """With the lag, the body's accelerations and the wheel torques at tread speeds ``u`` are
    those of the unlagged model prescribed ``u`` (the commands then only set ω̇)."""
    p0 = slip.params(p3at, ss.FLAT)
    p1 = slip.params(lagged(p3at, 0.2), ss.FLAT)
    y = state(p3at, 0.3, 0.02, 0.4, 0.25, 0.35)
    ref, ref_out = slip.rhs(y, 0.25, 0.35, SPEED, p0)
    got, got_out = slip.rhs(y, -0.6, 0.9, SPEED, p1)
    np.testing.assert_allclose(got[3:6], ref[3:6], rtol=1e-12)
    names = slip.output_names
    for n in ("tau_left", "tau_right", "rim_left", "rim_right"):
        assert got_out[names.index(n)] == pytest.approx(ref_out[names.index(n)], rel=1e-12)


def test_step_response_time_constant_is_tau(p3at):
    """Rim speeds stepped from rest to 0.4 m/s: the tread follows ``0.4 (1 − e^(−t/τ))``.
    Within 1e-6 m/s: LSODA at rtol 1e-6 on a 0.4 m/s signal, one decade of margin. LSODA is
    simulate's own choice for a lagged vehicle, though its rims are prescribed (RK45 for the
    same rims without a lag)."""
    tau = 0.2
    tr = ss.simulate(lagged(p3at, tau), inputs=ss.PrescribedSpeed.constant(0.4, 0.4),
                     duration=1.0, model="slip", output_dt=0.05)
    assert tr.settings["method"] == "LSODA"
    assert ss.simulate(p3at, inputs=ss.PrescribedSpeed.constant(0.4, 0.4), duration=0.1,
                       model="slip").settings["method"] == "RK45"
    r = p3at.geometry.wheel_radius
    want = 0.4 * (1 - np.exp(-tr.t / tau))
    names = tr.state_names
    for side in ("omega_left", "omega_right"):
        np.testing.assert_allclose(tr.states[:, names.index(side)] * r, want, atol=1e-6)
    # at t = τ the tread has made 1 − 1/e of the step (the definition of the time constant)
    k = int(np.argmin(np.abs(tr.t - tau)))
    assert tr.states[k, names.index("omega_left")] * r == pytest.approx(
        0.4 * (1 - math.exp(-1)), abs=1e-6)


def test_a_steady_turn_is_the_unlagged_one(p3at):
    """A constant turn (0.2, 0.5 m/s) after 3 s (15 τ, e^-15 = 3e-7 of the transient left):
    the yaw rate and speed are those without the lag within 1e-5 (the two runs' integration
    errors at rtol 1e-6 and what is left of the transient)."""
    kw = {"inputs": ss.PrescribedSpeed.constant(0.2, 0.5), "duration": 3.0, "model": "slip",
          "method": "LSODA"}
    ref = ss.simulate(p3at, **kw)
    got = ss.simulate(lagged(p3at, 0.2), **kw)
    np.testing.assert_allclose(got.velocity[-1], ref.velocity[-1], atol=1e-5)
    # and the lag did move the transient: 0.5 s in, the lagged robot turns visibly slower
    k = int(np.searchsorted(ref.t, 0.5))
    assert got.velocity[k, 2] < ref.velocity[k, 2] - 0.05 * abs(ref.velocity[-1, 2])


def test_compiled_and_scipy_agree_with_the_lag(p3at):
    """Compiled ROS34PW2 against scipy's LSODA on a lagged turn from rest: two stiff methods'
    errors at rtol 1e-6 over 2 s of ~0.4 m/s motion, 1e-5 m and 1e-5 rad/s (the
    tests/test_fast.py bounds for LSODA against ROS)."""
    pytest.importorskip("numba")
    kw = {"inputs": ss.PrescribedSpeed((0.0, 0.5), (0.3, 0.1), (0.3, 0.6)), "duration": 2.0,
          "model": "slip"}
    v = lagged(p3at, 0.25)
    ref = ss.simulate(v, **kw, method="LSODA")
    got = ss.simulate(v, **kw, method="ROS", backend="compiled")
    assert np.hypot(*(got.plane_xy[-1] - ref.plane_xy[-1])) < 1e-5
    np.testing.assert_allclose(got.velocity[-1], ref.velocity[-1], atol=1e-5)


def test_a_negative_tread_lag_is_refused_by_name(p3at):
    with pytest.raises(ss.ParameterError, match=r"contact\.tread_lag.*-0\.1"):
        lagged(p3at, -0.1)


def test_shared_lag_is_the_variance_weighted_minimum_of_the_terrains_profiles():
    """Profiles ``SSE_T(τ) = c_T + k_T (τ − m_T)²`` over ``n_T`` ticks: the shared τ minimises
    ``Σ SSE_T/s²_T`` with ``s²_T = c_T/n_T``, i.e. ``Σ w_T m_T / Σ w_T`` with
    ``w_T = k_T n_T / c_T`` (the parabola through the best grid point and its neighbours is
    exact for a quadratic: round-off only, 1e-9 s)."""
    from skidsteer.logs.fit import shared_lag

    t = np.linspace(0.0, 0.5, 26)
    terr = [(2.0, 40.0, 0.12, 1000), (0.5, 5.0, 0.3, 400), (9.0, 30.0, 0.22, 900)]
    profiles = [(t, c + k * (t - m) ** 2, n) for c, k, m, n in terr]
    w = [k * n / c for c, k, _, n in terr]
    want = sum(wi * m for wi, (_, _, m, _) in zip(w, terr)) / sum(w)
    assert shared_lag(profiles) == pytest.approx(want, abs=1e-9)
    # a noisier terrain (its residual c ten times larger, the same curvature) pulls less:
    # the result moves away from its minimum 0.3 s
    louder = [(t, p + 9 * terr[1][0], n) if i == 1 else (t, p, n)
              for i, (t, p, n) in enumerate(profiles)]
    assert abs(shared_lag(louder) - 0.3) > abs(want - 0.3) + 0.01
