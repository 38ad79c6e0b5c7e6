"""Stick pinned at its limit (issue 25): stuck states accepted right at the friction limit
and refused just past it, constructed analytically.

Every other stick test puts the state well inside or well outside the limit; these sit on
it, so a ``<=`` turned ``<``, a box put for the ellipse, or an axle's load put for a side's,
fails them. Relative margins of 1e-9 are far above round-off (1e-16 a value, a few
operations deep) and far below any physical change.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import skidsteer as ss
from skidsteer import models as _models
from skidsteer.physics import contact

MARGIN = 1e-9


def _params(p3at, mu_y=None, slope_deg=0.0):
    p = _models.get("coulomb").params(p3at, ss.Plane.from_degrees(slope_deg), None)
    return p if mu_y is None else p._replace(mu_y=mu_y)


@pytest.mark.parametrize("ux", [0.6, 0.8, 1.0 / math.sqrt(2)])
def test_each_contact_is_held_inside_its_ellipse_not_a_box(p3at, ux):
    """Equal loads N on the four contacts, side sums X = ux µ (2N) and axle sums
    Y = uy µy (2N), so every contact's utilisation is exactly √(ux² + uy²) (thesis 3.1.1's
    split of each sum like the loads). On the ellipse (uy = √(1 − ux²)) the state is held;
    scaled by 1 + 1e-9 it is refused, though each component stays below 1, where a box
    (|ux| ≤ 1 and |uy| ≤ 1) would hold it. µy ≠ µx (0.4 against 0.506) so a swapped
    coefficient fails too."""
    p = _params(p3at, mu_y=0.4)
    n = (50.0, 50.0, 50.0, 50.0)
    uy = math.sqrt(1.0 - ux * ux)
    for scale, held in ((1.0 - MARGIN, True), (1.0 + MARGIN, False)):
        x = scale * ux * p.mu * 100.0
        y = scale * uy * p.mu_y * 100.0
        assert contact._feasible(n, x, x, y, y, p) is held
        assert contact._feasible(n, -x, x, -y, y, p) is held  # any signs: an ellipse


def test_each_contact_uses_its_own_sides_and_axles_load(p3at):
    """Unequal loads (front-left 80 N, front-right 20 N, rear-left 40 N, rear-right 60 N):
    the left side carries N_L = 120 N, the front axle N_f = 100 N. A left-side sum at
    exactly µ N_L (no lateral force) is held by every left contact's share
    (X n_i/N_L ≤ µ n_i); 1e-9 more is refused. With the front axle's load (100 N) in place
    of the side's, 0.99 µ N_L would already be refused: the test below holds it."""
    p = _params(p3at)
    n = (80.0, 20.0, 40.0, 60.0)
    cap = p.mu * (n[0] + n[2])
    assert contact._feasible(n, cap * (1 - MARGIN), 0.0, 0.0, 0.0, p)
    assert not contact._feasible(n, cap * (1 + MARGIN), 0.0, 0.0, 0.0, p)
    assert contact._feasible(n, 0.99 * cap, 0.0, 0.0, 0.0, p)
    # a lateral front sum at µ N_f, likewise, on the front axle's own load
    cap_f = p.mu_y * (n[0] + n[1])
    assert contact._feasible(n, 0.0, 0.0, cap_f * (1 - MARGIN), 0.0, p)
    assert not contact._feasible(n, 0.0, 0.0, cap_f * (1 + MARGIN), 0.0, p)


@pytest.mark.parametrize("heading", [0.0, math.pi])  # facing up or down the slope
def test_held_wheels_stick_up_to_the_friction_angle_and_no_further(p3at, heading):
    """Coulomb model, wheels held, at rest on a slope, facing straight up (or down) it:
    by symmetry the sides share the slope's pull equally and no lateral force acts, so
    every contact's utilisation is ``m g sin α / (µ m g cos α) = tan α / µ`` whatever the
    load transfer (it moves load between the axles, but the side sums stay each side's own
    ``µ N_side`` share: thesis 3.1.1). Held at ``tan α = µ (1 − 1e-9)``; just past it the
    robot slides (``stuck`` 0, accelerating down the slope)."""
    m = _models.get("coulomb")
    mu = p3at.tyre.friction_coefficient
    for factor, held in ((1.0 - MARGIN, True), (1.0 + 1e-6, False)):
        slope = math.degrees(math.atan(mu * factor))
        p = _params(p3at, slope_deg=slope)
        d, out = m.rhs([0.0, 0.0, heading, 0.0, 0.0, 0.0, 0.0, 0.0], 0.0, 0.0,
                       contact.MODE_HOLD, p)
        assert out[contact.OUTPUT_NAMES.index("stuck")] == (1.0 if held else 0.0)
        if held:
            assert abs(d[3]) < 1e-9 and abs(d[5]) < 1e-9
        else:
            assert d[3] * math.cos(heading) < 0  # down the slope


def test_stuck_forces_that_would_do_positive_work_are_refused(p3at):
    """The guard against static friction adding energy: held wheels on the flat, the robot
    creeping forward at half the band (σ = vx = ε/2, within stick's reach). The stuck forces
    make the slip decay (they point backward: power ``F·s < 0``), so stick is accepted. The
    same force sums against a residual slip of the other sign would push along it
    (``F·s > 0``): ``_powers`` reports a positive power for every contact."""
    p = _params(p3at)
    eps = p.eps
    n = (44.0, 44.0, 44.0, 44.0)
    x = -10.0  # backward force sums on each side
    w_against = contact._powers(n, x, x, 0.0, 0.0, eps / 2, eps / 2, 0.0, 0.0, p)
    w_along = contact._powers(n, x, x, 0.0, 0.0, -eps / 2, -eps / 2, 0.0, 0.0, p)
    assert all(w < 0 for w in w_against)
    assert all(w > 0 for w in w_along)
    # the model at that state: held wheels creeping at ε/2 decay in stick
    m = _models.get("coulomb")
    d, out = m.rhs([0.0, 0.0, 0.0, eps / 2, 0.0, 0.0, 0.0, 0.0], 0.0, 0.0,
                   contact.MODE_HOLD, p)
    assert out[contact.OUTPUT_NAMES.index("stuck")] == 1.0
    assert d[3] == pytest.approx(-p.k_stick * eps / 2, rel=1e-9)  # σ̇ = −σ/τ_s


# ---- the wheels' rotation at its stick limit (massless sides, torque drive; issue 25) ----
#
# With every contact stuck the two massless sides turn together: their rim speeds are their
# contacts' ground speeds, whose difference the lateral rows fix (u̇_L − u̇_R = −t (ẇz + k wz)
# = 0), so only the common motion v̇x is free, driven by ρ_L + ρ_R. "One side held, the
# other rolling" is therefore the hold with one side's rolling resistance on its limit
# (the split clipped to it); past the limit of the sum both sides roll against their full
# rolling resistance. At rest on the flat the loads are N_side = m g / 2 on each side
# whatever the load transfer (it moves load between the axles), so c = fr m g / 2 a side.

def _rest(p3at, tau_l, tau_r, vx=0.0, wz=0.0):
    p = _params(p3at)
    d, out = _models.get("coulomb").rhs([0.0, 0.0, 0.0, vx, 0.0, wz, 0.0, 0.0], tau_l, tau_r,
                                        contact.MODE_TORQUE, p)
    return p, d, dict(zip(contact.OUTPUT_NAMES, out))


def test_parked_wheels_roll_against_the_full_rolling_resistance_past_the_hold(p3at):
    """Equal side torques τ from rest on the flat: held while 2τ/r ≤ 2c = fr m g (v̇x = 0);
    past it the wheels roll and the body accelerates at ``2τ/(m r) − fr g`` with every
    contact still stuck (closed form: the body's x equation with ρ = c on each side). At
    the limit (1 ± 1e-9) the two agree to 1e-9 of the push: continuous, no switch."""
    p = _params(p3at)
    c = p.fr * p.m * p.g / 2
    for factor in (1.0 - MARGIN, 1.0 + MARGIN, 1.5):
        tau = factor * c * p.r
        _, d, out = _rest(p3at, tau, tau)
        assert out["stuck"] == 1.0
        expected = max(0.0, 2 * tau / (p.m * p.r) - p.fr * p.g)
        # 1e-12 m/s²: round-off of forces of ~10 N over 36 kg, far below the 4e-10 m/s² of
        # the 1e-9 step past the limit
        assert d[3] == pytest.approx(expected, rel=1e-9, abs=1e-12)
        assert out["Fx1"] + out["Fx3"] == pytest.approx(tau / p.r - min(factor, 1.0) * c,
                                                        rel=1e-9)


@pytest.mark.parametrize("vx", [1e-9, -1e-9])
def test_a_residual_rotation_against_the_drive_keeps_the_rolling_resistance(p3at, vx):
    """The same rolling state (τ = 1.5 c r a side) with a residual body speed of ±1e-9 m/s,
    the wheels' rotation crossing zero as an integrator's step leaves it. The rolling
    resistance may do no positive work on that rotation, so its bound against the rotation
    fades out over the dead zone δ = 1e-3 ε (:func:`contact._rolling_range`: at
    ``|u| = 1e-9`` it is ``c (1 − 1e-9/δ)``); v̇x stays ``2τ/(m r) − fr g`` to
    ``fr g |u|/δ`` = 4e-5 m/s². Before, the rolling resistance switched to the smoothed
    kinetic value (≈ 0) for a residual against the drive: v̇x jumped by fr g = 0.42 m/s²
    at u = 0, where the solver chattered (the stalls of the benchmark's nearly-stuck runs)."""
    p = _params(p3at)
    c = p.fr * p.m * p.g / 2
    tau = 1.5 * c * p.r
    _, d, out = _rest(p3at, tau, tau, vx=vx)
    delta = contact._DEAD_SLIP * p.eps
    assert out["stuck"] == 1.0
    # bound: the faded range's share fr g |u|/δ, plus the rotation band's fade |u|/ε of it
    assert d[3] == pytest.approx(2 * tau / (p.m * p.r) - p.fr * p.g,
                                 abs=1.01 * p.fr * p.g * abs(vx) / delta)


def test_one_sides_rolling_resistance_on_its_limit_while_the_hold_holds(p3at):
    """Opposite torques from rest: τ_L/r = 4c, τ_R/r = (2f − 4)c. The hold needs
    ρ_L + ρ_R = (τ_L + τ_R)/r = 2fc; the split of least norm would put ρ_L past c (the
    capacities weight ρ by 1/(fr N), so it evens ρ out but leans with the torques'
    difference), so it is clipped: ρ_L = c exactly (the left side on its rolling limit),
    ρ_R = (2f − 1)c within its own, and the traction is each side's τ/r − ρ (the massless
    wheel's balance). Held at f = 1 − 1e-9 (every acceleration 0: at rest); at
    f = 1 + 1e-9 both sides roll against c, v̇x = 2c·1e-9/m, the traction unchanged to 1e-9:
    the held and rolling states meet at the limit."""
    p = _params(p3at)
    c = p.fr * p.m * p.g / 2
    for f in (1.0 - MARGIN, 1.0 + MARGIN):
        tau_l, tau_r = 4 * c * p.r, (2 * f - 4) * c * p.r
        _, d, out = _rest(p3at, tau_l, tau_r)
        assert out["stuck"] == 1.0
        assert out["Fx1"] + out["Fx3"] == pytest.approx(3 * c, rel=1e-12)  # τ_L/r − c
        rho_r = (2 * f - 1) * c if f < 1 else c
        assert out["Fx2"] + out["Fx4"] == pytest.approx(tau_r / p.r - rho_r, rel=1e-12)
        # 1e-12 m/s²: round-off, against the 4e-10 m/s² of the step past the limit
        assert d[3] == pytest.approx(max(0.0, 2 * (f - 1) * c / p.m), abs=1e-12)
        assert abs(d[5]) < 1e-12
    # the split itself: the left side's ρ on its limit, the right's the rest of the sum
    tau_l, tau_r = 4 * c * p.r, -2.2 * c * p.r
    ok, _, _, rho, _, _ = contact._stick_free(0.0, 0.0, 0.0, 0.0, 0.0, tau_l, tau_r, 0.0, 0.0,
                                              -p.g, p.k_stick, p)
    assert ok
    assert rho[0] == pytest.approx(c, rel=1e-12)
    assert rho[1] == pytest.approx(0.8 * c, rel=1e-12)


def test_rolling_range_fades_the_bound_against_the_rotation(p3at):
    """A parked side's static rolling resistance ρ lies in ``[−c, c]`` at zero rim speed
    and may not do positive work on a residual rotation u (``ρ u ≥ 0``): the bound against
    u is ``c (1 − |u|/δ)`` over the dead zone δ = 1e-3 ε, and 0 beyond it. Continuous in u,
    so a rotation crossing zero moves the held split continuously."""
    p = _params(p3at)
    c, delta = 7.5, contact._DEAD_SLIP * p.eps
    assert contact._rolling_range(c, 0.0, p) == (-c, c)
    assert contact._rolling_range(c, 0.25 * delta, p) == pytest.approx((-0.75 * c, c))
    assert contact._rolling_range(c, -0.25 * delta, p) == pytest.approx((-c, 0.75 * c))
    assert contact._rolling_range(c, 2 * delta, p) == (0.0, c)
    assert contact._rolling_range(c, -2 * delta, p) == (-c, 0.0)


@pytest.mark.parametrize(("lam", "x", "expected"), [
    (1.0, 0.5, 1.0 - 0.5 ** 4), (1.0, 0.0, 1.0), (0.5, 1.0, 0.0), (0.5, 3.0, 0.0),
    (0.0, 0.3, 0.0), (0.7, 0.0, 0.7), (0.5, 0.5, 0.5 * (1.0 - 0.5 ** 4)),
    (1.0, 0.02, 1.0 - 1.6e-7)])
def test_band_weight_is_nearly_one_at_the_stick_limit_and_zero_at_the_bands_edge(lam, x,
                                                                                 expected):
    """``λ (1 − x⁴)``, x = the largest slip component over ε (clipped at 1): 0 at the band's
    edge and where traction alone is at the limit (λ = 0), λ at zero slip, and at the stick
    limit (λ = 1) within 1.6e-7 of the stuck state's 1 at a residual slip of ε/50."""
    eps = 0.01
    got = contact._band_weight(lam, 0.0, -x * eps, 0.0, 0.0, eps)
    assert got == pytest.approx(expected, rel=1e-9, abs=1e-12)


def test_a_spin_held_at_the_contacts_limit_with_a_residual_yaw_is_continuous(p3at):
    """Opposite torques ∓τ from rest on the flat with a residual yaw rate of 1e-3 rad/s (the
    lateral slips 1e-4 m/s, a hundredth of ε, not yet decayed): bisect τ for the stick
    limit of the contacts (``stuck`` 1 below, 0 above) and compare the accelerations 1e-9
    either side. Held, the yaw rate decays, ẇz = −k wz; just past, the lateral forces are
    held on the worst contact's ellipse (λ → 1) at weight → 1, so ẇz moves by the 1e-9 step's
    share (1.5e-7 rad/s², the slope there is ~150 rad/s² per unit of τ/τ*) and the band
    weight's ``x⁴`` = 3e-8. Before, the weight λ (1 − x) left the kinetic law's share
    x = 1.3 % at the limit: ẇz jumped from −0.05 to +0.35 rad/s²."""
    wz = 1e-3
    lo, hi = 0.1, 20.0
    assert _rest(p3at, -lo, lo, wz=wz)[2]["stuck"] == 1.0
    assert _rest(p3at, -hi, hi, wz=wz)[2]["stuck"] == 0.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if _rest(p3at, -mid, mid, wz=wz)[2]["stuck"] == 1.0:
            lo = mid
        else:
            hi = mid
    p, d_in, _ = _rest(p3at, -lo * (1 - MARGIN), lo * (1 - MARGIN), wz=wz)
    _, d_out, out = _rest(p3at, -hi * (1 + MARGIN), hi * (1 + MARGIN), wz=wz)
    assert out["stuck"] < 1.0
    assert d_in[5] == pytest.approx(-p.k_stick * wz, rel=1e-9)
    # 1e-5 rad/s²: 60 times the 1e-9 step's share, 35,000 times below the jump before
    assert abs(d_out[5] - d_in[5]) < 1e-5
    assert abs(d_out[3] - d_in[3]) < 1e-5


def _box_residuals(p, n, xl, xr, vx, vy, wz, gy, k):
    """``contact._lateral_box``'s sums, their bounds and the slip rows' residuals
    ``σ̇ + kσ`` from the body's y and yaw equations, written out here independently."""
    yf, yb = contact._lateral_box(n, xl, xr, vx, vy, wz, gy, k, p)
    ht, a, b = p.half_track, p.a, p.b
    dvy = (yf + yb) / p.m + gy - wz * vx
    dwz = (a * yf - b * yb + ht * (xr - xl)) / p.izz
    sf, sb = vy + wz * a, vy - wz * b
    res = (dvy + a * dwz + k * sf, dvy - b * dwz + k * sb)
    nl, nr_ = n[0] + n[2], n[1] + n[3]
    ux2 = ((xl / (p.mu * nl)) ** 2, (xr / (p.mu * nr_)) ** 2)
    limits = (p.mu_y * (n[0] + n[1]) * math.sqrt(1.0 - max(ux2)),
              p.mu_y * (n[2] + n[3]) * math.sqrt(1.0 - max(ux2)))
    return (yf, yb), (sf, sb), limits, res


@pytest.mark.parametrize("seed", range(6))
def test_lateral_box_is_coulombs_law_per_axle(p3at, seed):
    """The Karnopp state's lateral sums (``_lateral_box``) over random states: each axle
    either stuck (its slip row ``σ̇ + kσ = 0`` met, force inside its range) or on a bound of
    its range with the row's residual on the side that bound resists (upper: ≤ 0, lower:
    ≥ 0): the complementarity conditions of the box problem. The range is ``|Y| ≤ L`` (the
    room each contact's ellipse leaves beside its side's traction, the tighter of the axle's
    two) and no positive work beyond the dead zone (``Y σ ≤ 0`` where ``|σ| ≥ δ``). A
    scaled state (both sums by one λ, as before) meets neither the row nor the bound on the
    axle that is not at its limit. Tolerances: 1e-9 m/s² on a residual of terms ≈ 10 m/s²
    (round-off of a 2×2 solve), 1e-9 N on a bound."""
    rng = np.random.default_rng(seed)
    p = _params(p3at)
    delta = contact._DEAD_SLIP * p.eps
    on_bound = inside = 0
    for _ in range(200):
        n = tuple(rng.uniform(20.0, 70.0, 4))
        nl, nr_ = n[0] + n[2], n[1] + n[3]
        xl, xr = rng.uniform(-0.9, 0.9) * p.mu * nl, rng.uniform(-0.9, 0.9) * p.mu * nr_
        vx = rng.uniform(-0.01, 0.01)
        vy, wz = rng.uniform(-0.005, 0.005), rng.uniform(-0.03, 0.03)
        gy, k = rng.uniform(-6.0, 6.0), p.k_stick
        (yf, yb), slips, limits, res = _box_residuals(p, n, xl, xr, vx, vy, wz, gy, k)
        for y, s, lim, r in zip((yf, yb), slips, limits, res):
            hi = lim if s <= 0.0 else lim * max(0.0, 1.0 - s / delta)
            lo = -lim if s >= 0.0 else -lim * max(0.0, 1.0 + s / delta)
            assert lo - 1e-9 <= y <= hi + 1e-9
            if y >= hi - 1e-9 and hi > lo:
                assert r <= 1e-9
                on_bound += 1
            elif y <= lo + 1e-9 and hi > lo:
                assert r >= -1e-9
                on_bound += 1
            else:
                assert abs(r) <= 1e-9
                inside += 1
    assert on_bound > 20 and inside > 20  # both kinds of axle were drawn


def test_lateral_box_moves_continuously_as_an_axle_reaches_its_limit(p3at):
    """Sweep the lateral gravity ``g_y`` through the front axle reaching its limit and then
    the rear: the sums move by at most W⁻¹'s norm times the step (Lipschitz, the box
    problem's solution; 1 N per 1e-4 m/s² is ~10⁴ times that bound), where a switch between
    candidate states would jump by newtons."""
    p = _params(p3at)
    n = (40.0, 40.0, 45.0, 45.0)
    xl, xr = 0.6 * p.mu * 85.0, -0.3 * p.mu * 85.0
    prev = None
    states = set()
    for i in range(2001):
        gy = -9.0 + 9e-3 * i
        (yf, yb), _, limits, _ = _box_residuals(p, n, xl, xr, 0.0, 0.0, 0.0, gy, p.k_stick)
        states.add((abs(abs(yf) - limits[0]) < 1e-9, abs(abs(yb) - limits[1]) < 1e-9))
        if prev is not None:
            assert abs(yf - prev[0]) + abs(yb - prev[1]) < 1.0
        prev = (yf, yb)
    assert len(states) >= 3  # the sweep went through stuck, one axle and both at the limit
