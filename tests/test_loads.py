"""Closed-form checks of the wheel normal loads (:mod:`skidsteer.physics.loads`).

Every expected value below is derived in its test's docstring from rigid-body statics, not
from the module's code. Common setting (REP-103 body axes, origin at the CG): wheels 1..4 =
FL, FR, RL, RR at ``(a, t/2), (a, −t/2), (−b, t/2), (−b, −t/2)``, contacts at height ``−h``.
Round numbers (m = 40 kg, g = 10 m/s², a = 0.15 m, b = 0.10 m, t = 0.4 m, h = 0.2 m) keep the
hand arithmetic exact; a ≠ b so that swapping them changes every answer.
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

import skidsteer as ss
from skidsteer.physics.loads import clip_liftoff, static_loads, tyre_spring, wheel_loads
from skidsteer.vehicle import STANDARD_GRAVITY

M, G, A, B, T, H = 40.0, 10.0, 0.15, 0.10, 0.4, 0.2
L = A + B
W = M * G  # 400 N
# Products and sums of a few binary fractions: round-off of order 1e-13 N on loads of ~100 N.
EXACT = 1e-9


def contacts(a=A, b=B, t=T, h=H) -> np.ndarray:
    """Contact points of FL, FR, RL, RR relative to the CG, body axes, m."""
    return np.array([[a, t / 2, -h], [a, -t / 2, -h], [-b, t / 2, -h], [-b, -t / 2, -h]])


def residual(n, gravity, tangential, a=A, b=B, t=T, h=H, m=M) -> np.ndarray:
    """Net force z and net moment x, y about the CG (N, N·m) of the loads ``n``.

    ``gravity`` is g in body axes (m/s²), ``tangential`` the total tyre force in the ground
    plane (N, body x and y), put at the first contact: its moment about body x and y depends
    only on its height ``−h``, not on which contact carries it.
    """
    r = contacts(a, b, t, h)
    forces = np.zeros((4, 3))
    forces[:, 2] = n
    forces[0, :2] += tangential
    weight = m * np.asarray(gravity)
    moment = np.cross(r, forces).sum(axis=0)  # gravity acts at the CG: no moment
    total = forces.sum(axis=0) + weight
    return np.array([total[2], moment[0], moment[1]])


def test_level_ground_at_rest_is_the_lever_rule():
    """At rest on level ground: N_f = W b/L, N_r = W a/L (moments about the CG), halved per
    side by symmetry: N_f = 400·0.10/0.25 = 160 N, N_r = 240 N, per wheel 80 and 120 N."""
    n = wheel_loads(M, A, B, T, H, -G, 0.0, 0.0)
    np.testing.assert_allclose(n, [80.0, 80.0, 120.0, 120.0], rtol=0, atol=EXACT)


def test_longitudinal_transfer_under_constant_acceleration():
    """Driving forward at a_x = 2 m/s² on level ground (as Gillespie, *Fundamentals of
    Vehicle Dynamics*, SAE 1992, ch. 2; derived here from moments about the CG): the traction
    m a_x acts at the contacts, h below the CG, so the pitch balance is
    ``a N_f − b N_r + h m a_x = 0`` with
    ``N_f + N_r = W``: N_f = (b W − h m a_x)/L = (40 − 16)/0.25 = 96 N and N_r = 304 N, so
    48 and 152 N per wheel: the front unloads."""
    n = wheel_loads(M, A, B, T, H, -G, 2.0, 0.0)
    np.testing.assert_allclose(n, [48.0, 48.0, 152.0, 152.0], rtol=0, atol=EXACT)
    np.testing.assert_allclose(residual(n, (0, 0, -G), (M * 2.0, 0.0)), 0.0, atol=EXACT)
    braking = wheel_loads(M, A, B, T, H, -G, -2.0, 0.0)  # mirror: (40 + 16)/0.25 = 224 N
    np.testing.assert_allclose(braking, [112.0, 112.0, 88.0, 88.0], rtol=0, atol=EXACT)


def test_front_axle_unloads_exactly_at_the_wheelie_threshold():
    """N_f = (b W − h m a_x)/L is zero at a_x = g b/h = 5 m/s², everything on the rear."""
    n = wheel_loads(M, A, B, T, H, -G, G * B / H, 0.0)
    np.testing.assert_allclose(n, [0.0, 0.0, W / 2, W / 2], rtol=0, atol=EXACT)


def test_lateral_transfer_in_a_steady_left_turn():
    """Steady turn at v_x = 1 m/s, yaw rate ω = 3 rad/s (left, counter-clockwise): with
    v̇ = 0, the tyre force per unit mass is ``A = ω × v − g_B``, whose y part is
    ``ω v_x = 3 m/s²`` towards the centre (+y). Roll balance about the CG:
    ``(t/2)(N_left − N_right) = −h m A_y`` ⇒ N_left − N_right = −2·0.2·40·3/0.4 = −120 N:
    the outer (right) wheels gain. Thesis product split, f_L = ½ − h m A_y/(t W) = 0.35:
    N_f = 160 N gives 56 / 104 N, N_r = 240 N gives 84 / 156 N."""
    omega, vx = 3.0, 1.0
    a_y = np.cross([0.0, 0.0, omega], [vx, 0.0, 0.0])[1]
    n = wheel_loads(M, A, B, T, H, -G, 0.0, a_y)
    np.testing.assert_allclose(n, [56.0, 104.0, 84.0, 156.0], rtol=0, atol=EXACT)
    np.testing.assert_allclose(residual(n, (0, 0, -G), (0.0, M * a_y)), 0.0, atol=EXACT)


def test_inner_wheels_unload_at_the_static_stability_factor():
    """Rollover threshold: the inner side's share ½ − h A_y/(t g) is zero at
    A_y = g t/(2h) = 10 m/s² (the static stability factor t/2h, times g)."""
    n = wheel_loads(M, A, B, T, H, -G, 0.0, G * T / (2 * H))
    np.testing.assert_allclose(n, [0.0, 160.0, 0.0, 240.0], rtol=0, atol=EXACT)


def test_combined_transfer_is_the_product_split():
    """a_x = 2, a_y = −3 (right turn while accelerating): N_f = 96, N_r = 304 as above,
    f_L = ½ + 24/160 = 0.65 (the left is now outside): 62.4, 33.6, 197.6, 106.4 N. The loads
    balance the moments of the tyre forces about the CG whatever their split."""
    n = wheel_loads(M, A, B, T, H, -G, 2.0, -3.0)
    np.testing.assert_allclose(n, [62.4, 33.6, 197.6, 106.4], rtol=0, atol=EXACT)
    np.testing.assert_allclose(residual(n, (0, 0, -G), (M * 2.0, -M * 3.0)), 0.0, atol=EXACT)


def test_loads_carry_the_normal_component_of_gravity_only():
    """On a slope the plane carries −m g_z: g_z = −g cos 20° gives Σ N = 400 cos 20° N."""
    gz = -G * math.cos(math.radians(20.0))
    n = wheel_loads(M, A, B, T, H, gz, 0.0, 0.0)
    assert sum(n) == pytest.approx(-M * gz, rel=1e-12)
    np.testing.assert_allclose(n, np.array([B, B, A, A]) / L * (-M * gz) / 2, rtol=1e-12)


def body_gravity(slope, uphill, heading, g):
    """Gravity in body axes from the slope's geometry, without the frames code.

    The plane z = tan α (x cos β + y sin β) has unit normal n = (−sin α cos β, −sin α sin β,
    cos α), in-plane uphill u = (cos α cos β, cos α sin β, sin α) and level contour c =
    (−sin β, cos β, 0) = n × u (to the left when facing uphill). Heading ψ is measured from
    plane x, and the plane frame is world rotated about c, which keeps angles from uphill:
    facing δ = ψ − β from uphill, body x = cos δ u + sin δ c, body y = n × x, body z = n.
    """
    sa, ca, sb, cb = math.sin(slope), math.cos(slope), math.sin(uphill), math.cos(uphill)
    n = np.array([-sa * cb, -sa * sb, ca])
    u = np.array([ca * cb, ca * sb, sa])
    c = np.array([-sb, cb, 0.0])
    d = heading - uphill
    x = math.cos(d) * u + math.sin(d) * c
    y = np.cross(n, x)
    g_w = np.array([0.0, 0.0, -g])
    return np.array([g_w @ x, g_w @ y, g_w @ n])


@pytest.mark.parametrize(("slope", "uphill", "heading"), [
    (10.0, 0.0, 0.0), (15.0, 40.0, 95.0), (-12.0, 200.0, 330.0), (20.0, -70.0, 160.0)])
def test_static_split_on_a_slope_at_any_azimuth_and_heading(slope, uphill, heading):
    """At rest on a slope the tyres hold ``−m g_B`` in the ground plane and the loads balance
    ``−m g_Bz`` and the moments about the CG; with the thesis's product split (3.1.1: N₁/N₂ =
    N₃/N₄, front/rear times left/right) those three equations fix the four loads."""
    vehicle = SimpleNamespace(
        mass=SimpleNamespace(mass=M),
        geometry=SimpleNamespace(cg_to_front_axle=A, cg_to_rear_axle=B, track=T, cg_height=H))
    plane = ss.Plane.from_degrees(slope, uphill)
    psi = math.radians(heading)
    n = np.array(static_loads(vehicle, plane, psi))
    g_b = body_gravity(plane.slope, plane.uphill, psi, STANDARD_GRAVITY)
    np.testing.assert_allclose(residual(n, g_b, -M * g_b[:2]), 0.0, atol=EXACT)
    assert n[0] * n[3] == pytest.approx(n[1] * n[2], rel=1e-12)  # the product split
    assert np.all(n > 0)  # these slopes lift no wheel


def test_facing_uphill_shifts_load_to_the_rear_by_the_tangent():
    """Facing straight up a slope α at rest: N_f/N_r = (b − h tan α)/(a + h tan α) (moments
    about the rear and front contacts of the weight, whose line of action leans back by
    h tan α along the plane). For α = 10°: (0.10 − 0.035265)/(0.15 + 0.035265)."""
    vehicle = SimpleNamespace(
        mass=SimpleNamespace(mass=M),
        geometry=SimpleNamespace(cg_to_front_axle=A, cg_to_rear_axle=B, track=T, cg_height=H))
    tan = math.tan(math.radians(10.0))
    n = static_loads(vehicle, ss.Plane.from_degrees(10.0, 30.0), math.radians(30.0))
    assert (n[0] + n[1]) / (n[2] + n[3]) == pytest.approx((B - H * tan) / (A + H * tan),
                                                          rel=1e-12)
    assert n[0] == pytest.approx(n[1], rel=1e-12)  # no roll: left and right equal
    # across the slope, uphill on the robot's right (heading = uphill + 90°): the left side
    # is downhill and carries (½ + h tan α / t) of each axle
    n = static_loads(vehicle, ss.Plane.from_degrees(10.0, 30.0), math.radians(120.0))
    assert n[0] / (n[0] + n[1]) == pytest.approx(0.5 + H * tan / T, rel=1e-12)
    assert n[2] / (n[2] + n[3]) == pytest.approx(0.5 + H * tan / T, rel=1e-12)


def test_pioneer_static_loads_use_standard_gravity(p3at):
    """The shipped robot at rest on level ground carries exactly its weight m g0."""
    n = static_loads(p3at, ss.FLAT, 0.7)
    assert sum(n) == pytest.approx(p3at.mass.mass * STANDARD_GRAVITY, rel=1e-12)


# --------------------------------------------------------------------------------------------
# lift-off clipping


def test_clipping_leaves_loads_that_are_all_down_untouched():
    n = wheel_loads(M, A, B, T, H, -G, 2.0, -3.0)
    assert clip_liftoff(n) is n  # not even round-off


def test_clipping_a_lifted_front_axle_keeps_the_total_on_the_rear():
    """a_x = 8 m/s² > g b/h: N_f = (40 − 64)/0.25 = −96 N, N_r = 496 N. The body pivots on
    the rear axle, which takes all of W = 400 N, split left/right as before (even here)."""
    n = wheel_loads(M, A, B, T, H, -G, 8.0, 0.0)
    assert n[0] == pytest.approx(-48.0, abs=EXACT)  # the input really has a lifted wheel
    np.testing.assert_allclose(clip_liftoff(n), [0.0, 0.0, 200.0, 200.0], atol=EXACT)


def test_clipping_a_lifted_side_keeps_the_total_and_the_front_rear_split():
    """A_y = 15 m/s² > g t/(2h): f_L = ½ − 0.2·40·15/(0.4·400) = −0.25, both left wheels
    negative. Clipped, the right side carries W = 400 N with the level front/rear split
    160 / 240 N; a_x = 1 m/s² as well moves 32 N of it rearward: 128 / 272 N."""
    n = wheel_loads(M, A, B, T, H, -G, 1.0, 15.0)
    assert n[0] < 0 and n[2] < 0
    np.testing.assert_allclose(clip_liftoff(n), [0.0, 128.0, 0.0, 272.0], atol=EXACT)


def test_clipping_a_corner_keeps_the_total_on_the_opposite_wheel():
    """Front lifted and left lifted together: only RR stays down and takes all W."""
    n = wheel_loads(M, A, B, T, H, -G, 8.0, 15.0)
    assert sum(n) == pytest.approx(W, rel=1e-12)
    np.testing.assert_allclose(clip_liftoff(n), [0.0, 0.0, 0.0, W], atol=EXACT)


def test_clipping_the_mirror_corner():
    """Braking hard (front carries more than W) in a right turn: only FL stays down."""
    n = wheel_loads(M, A, B, T, H, -G, -20.0, -15.0)  # N_r = (60 − 160)/0.25 < 0, f_R < 0
    np.testing.assert_allclose(clip_liftoff(n), [W, 0.0, 0.0, 0.0], atol=EXACT)


def test_clipping_with_no_net_load_gives_zero():
    """Upside down or in free fall (Σ N ≤ 0) there is nothing to share: all zero."""
    assert clip_liftoff((-1.0, 0.5, 0.2, 0.1)) == (0.0, 0.0, 0.0, 0.0)
    assert clip_liftoff((-1.0, 0.5, 0.3, 0.2)) == (0.0, 0.0, 0.0, 0.0)  # exactly zero total


def test_clipping_leaves_touching_and_light_wheels_untouched():
    """The no-change promise holds for every load ≥ 0: a wheel exactly at lift-off (N = 0,
    the rollover threshold above) and loads below 1 N (a light robot) are returned as given."""
    touching = wheel_loads(M, A, B, T, H, -G, 0.0, G * T / (2 * H))
    touching = (0.0, touching[1], 0.0, touching[3])
    assert clip_liftoff(touching) is touching
    light = wheel_loads(0.2, A, B, T, H, -G, 1.0, 0.5)  # 2 N in all, each below 1 N
    assert max(light) < 1.0 and min(light) > 0.0
    assert clip_liftoff(light) is light


def test_clipped_loads_are_never_negative_and_keep_any_positive_total():
    """Whatever four loads come in (also ones that are not a product split, and totals below
    1 N), the clipped loads are ≥ 0 and sum to the same positive total: lift-off moves load,
    it neither creates nor removes it."""
    rng = np.random.default_rng(15)
    for scale in (0.3, 300.0):
        for raw in rng.normal(0.4, 1.0, size=(400, 4)) * scale:
            total = raw.sum()
            if total <= 0.0:
                continue
            out = clip_liftoff(tuple(raw))
            assert min(out) >= 0.0, raw
            # a sum of four products of fractions of the total: a few ulp of it
            assert sum(out) == pytest.approx(total, rel=1e-12), raw


def test_tyre_spring_deflects_by_its_deflection_at_the_mean_load_and_damps_at_its_ratio():
    """A corner is a quarter of the mass on one tyre: the spring ``k`` carries the mean static
    wheel load ``m g/4`` at the given deflection (``k d = m g/4``), and ``c`` is ζ times the
    critical damping ``2 √(k m/4)`` of that mass on that spring: the corner's natural
    frequency ``ω = √(k/(m/4))`` and ``c = 2 ζ (m/4) ω`` (the damped oscillator's definition
    of ζ). m = 12 kg, d = 4 mm, ζ = 0.3: not 1 or ¼, so a factor dropped or inverted shows."""
    m, d, zeta = 12.0, 0.004, 0.3
    k, c = tyre_spring(m, d, zeta)
    quarter = m / 4
    # a product and a quotient of a few floats: rounding of a few ulp
    assert k * d == pytest.approx(quarter * STANDARD_GRAVITY, rel=1e-14)
    omega = math.sqrt(k / quarter)
    assert c / (2 * quarter * omega) == pytest.approx(zeta, rel=1e-14)
    assert STANDARD_GRAVITY / omega**2 == pytest.approx(d, rel=1e-14)  # static sag g/ω² = d
