"""Closed-form checks of every friction law (issue 4)."""

import math

import numpy as np
import pytest

from skidsteer.physics import friction as fr

N, MU, MUY, EPS = 90.0, 0.506, 0.35, 0.01
K, L = 0.01, 0.04

LAWS = {
    "friction-circle": lambda sx, sy, vr=0.0: fr.friction_circle(sx, sy, N, MU, EPS),
    "anisotropic": lambda sx, sy, vr=0.0: fr.anisotropic(sx, sy, N, MU, MUY, EPS),
    "shear-displacement": lambda sx, sy, vr=0.0: fr.shear_displacement(sx, sy, vr, N, MU, MUY,
                                                                       K, L, EPS),
}


@pytest.mark.parametrize("law", LAWS)
def test_no_force_without_slip(law):
    for vr in (0.0, 0.7):
        assert LAWS[law](0.0, 0.0, vr) == (0.0, 0.0)


@pytest.mark.parametrize("law", LAWS)
def test_locked_wheel_dragged_sideways_gives_mu_n(law):
    """A locked wheel (rim speed 0) dragged sideways at 0.5 m/s: full sliding friction."""
    fx, fy = LAWS[law](0.0, 0.5, 0.0)
    mu_lat = MU if law == "friction-circle" else MUY
    assert fx == 0.0
    # shear law: q = |s| l / (K ε) = 200, so 1 − (1 − e^−q)/q = 0.995; the others are exact
    assert fy == pytest.approx(-mu_lat * N, rel=0.006 if law == "shear-displacement" else 1e-12)


@pytest.mark.parametrize("law", LAWS)
def test_locked_wheel_dragged_lengthwise_gives_mu_n(law):
    fx, fy = LAWS[law](-0.8, 0.0, 0.0)
    assert fy == 0.0
    assert fx == pytest.approx(MU * N, rel=0.004 if law == "shear-displacement" else 1e-12)


@pytest.mark.parametrize("law", LAWS)
def test_force_opposes_slip_and_stays_in_its_friction_set(law):
    rng = np.random.default_rng(3)
    for sx, sy, vr in rng.normal(size=(200, 3)):
        fx, fy = LAWS[law](sx, sy, vr)
        assert fx * sx + fy * sy <= 0.0  # dissipative
        mux, muy = (MU, MU) if law == "friction-circle" else (MU, MUY)
        assert (fx / mux) ** 2 + (fy / muy) ** 2 <= N**2 * (1 + 1e-12)


def test_anisotropic_direction_is_maximum_dissipation():
    """On the ellipse, −N M² s/|Ms| maximises −F·s; check against a brute-force search."""
    s = np.array([0.3, -0.4])
    fx, fy = fr.anisotropic(*s, N, MU, MUY, EPS)
    th = np.linspace(0, 2 * np.pi, 200001)
    cand = np.column_stack([MU * N * np.cos(th), MUY * N * np.sin(th)])
    best = cand[np.argmax(-(cand @ s))]
    np.testing.assert_allclose([fx, fy], best, atol=1e-3 * N)


def test_shear_law_tends_to_mu_n_at_large_slip():
    vr = 1.0
    for s in (1.0, 10.0, 100.0):
        fx, _ = fr.shear_displacement(-s, 0.0, vr, N, MU, MUY, K, L, EPS)
        q = s * L / (K * math.hypot(vr, EPS))
        assert fx == pytest.approx(MU * N * (1 - (1 - math.exp(-q)) / q), rel=1e-12)
    fx, _ = fr.shear_displacement(-1e4, 0.0, vr, N, MU, MUY, K, L, EPS)
    assert fx == pytest.approx(MU * N, rel=1e-3)  # 1/q = 2.5e-5


def test_shear_law_is_linear_at_small_slip_with_the_modulus_slope():
    """Small slip: F ≈ µ N l |s| / (2 K v_r) — the slope the modulus implies."""
    vr = 0.8
    slope = MU * N * L / (2 * K * math.hypot(vr, EPS))
    for s in (1e-6, 1e-5, 1e-4):
        fx, _ = fr.shear_displacement(-s, 0.0, vr, N, MU, MUY, K, L, EPS)
        # next term of the series is −q²/6 relative to q/2: relative error q/3, q ≤ 6e-4
        assert fx == pytest.approx(slope * s, rel=3e-4)
    # stiffer tyre (smaller K) -> steeper slope, in proportion
    f_soft = fr.shear_displacement(-1e-5, 0.0, vr, N, MU, MUY, 2 * K, L, EPS)[0]
    f_stiff = fr.shear_displacement(-1e-5, 0.0, vr, N, MU, MUY, K, L, EPS)[0]
    assert f_stiff / f_soft == pytest.approx(2.0, rel=1e-4)


def test_smooth_sign_is_exact_outside_the_band_and_c1_inside():
    assert fr.smooth_sign(0.02, 0.01) == 1.0 and fr.smooth_sign(-0.01, 0.01) == -1.0
    assert fr.smooth_sign(0.0, 0.01) == 0.0
    # slope 0 at the band edge: the one-sided quotient there is 1.5 h/ε² (1.5e-5 for h = 1e-9)
    h = 1e-9
    assert (fr.smooth_sign(0.01 - h, 0.01) - 1.0) / h == pytest.approx(0.0, abs=1e-4)
    assert (fr.smooth_sign(h, 0.01) / h) == pytest.approx(1.5 / 0.01, rel=1e-6)


# --------------------------------------------------------------------------------------------
# closed forms at a general slip direction, inside and outside the regularisation band


def test_friction_circle_closed_form_in_any_direction():
    """Sliding (|s| ≥ ε): F = −µN s/|s|, magnitude µN whatever the direction. Inside the band
    the magnitude is µN (1.5 u − 0.5 u³), u = |s|/ε, still along −s."""
    s = np.array([0.3, -0.4])  # |s| = 0.5
    np.testing.assert_allclose(fr.friction_circle(*s, N, MU, EPS), -MU * N * s / 0.5,
                               rtol=1e-12)
    small = s * EPS / 0.5 * 0.4  # |s| = 0.4 ε
    mag = MU * N * (1.5 * 0.4 - 0.5 * 0.4**3)
    np.testing.assert_allclose(fr.friction_circle(*small, N, MU, EPS), -mag * s / 0.5,
                               rtol=1e-12)


def test_anisotropic_closed_form_lies_on_the_ellipse():
    """Sliding at s = (0.3, −0.4): F = −N (µx² sx, µy² sy)/sqrt(µx² sx² + µy² sy²), on the
    boundary (Fx/µx)² + (Fy/µy)² = N². Inside the band (|s| = 0.4 ε, the band is on the slip
    speed |s|, not on |M s|) the same direction, scaled by 1.5·0.4 − 0.5·0.4³."""
    sx, sy = 0.3, -0.4
    root = math.sqrt((MU * sx) ** 2 + (MUY * sy) ** 2)
    expected = np.array([-N * MU**2 * sx / root, -N * MUY**2 * sy / root])
    got = np.array(fr.anisotropic(sx, sy, N, MU, MUY, EPS))
    np.testing.assert_allclose(got, expected, rtol=1e-12)
    assert (got[0] / MU) ** 2 + (got[1] / MUY) ** 2 == pytest.approx(N**2, rel=1e-12)
    k = 0.4 * EPS / 0.5
    np.testing.assert_allclose(fr.anisotropic(k * sx, k * sy, N, MU, MUY, EPS),
                               expected * (1.5 * 0.4 - 0.5 * 0.4**3), rtol=1e-12)


def test_anisotropic_with_equal_coefficients_is_the_circle():
    for s in ((0.3, -0.4), (0.002, 0.001), (-1.0, 0.0)):
        np.testing.assert_allclose(fr.anisotropic(*s, N, MU, MU, EPS),
                                   fr.friction_circle(*s, N, MU, EPS), rtol=1e-12)


def test_force_scales_with_the_normal_load():
    """Every law is proportional to N (Coulomb; Wong–Chiang with uniform pressure N/(l b))."""
    for law in (lambda n: fr.friction_circle(0.2, 0.1, n, MU, EPS),
                lambda n: fr.anisotropic(0.2, 0.1, n, MU, MUY, EPS),
                lambda n: fr.shear_displacement(0.2, 0.1, 0.5, n, MU, MUY, K, L, EPS)):
        np.testing.assert_allclose(law(3 * N), 3 * np.array(law(N)), rtol=1e-12)


@pytest.mark.parametrize("q", [1e-7, 1e-6, 2e-6, 1e-5, 3e-4, 9e-4, 1e-3, 0.5, 2.0, 30.0])
def test_shear_saturation_is_the_patch_average(q):
    """(1/q) ∫₀^q (1 − e^(−x)) dx = 1 − (1 − e^(−q))/q: compare with numerical quadrature of
    the integrand (its own error under 1e-13), so the closed form and its small-q series
    (q/2 − q²/6 + q³/24 …) are both checked, the series' terms each by more than the
    tolerance (q³/24 is 6.8e-8 of the sum at 9e-4). The tolerance, 1e-10, is the larger
    of the two forms' errors near their cut at 1e-3: the series' first omitted term q⁴/120
    (2e-11 of the sum) and the closed form's cancellation, about 2e-16/q² (6e-11). The
    former cut, to q/2 below 1e-6, was 3e-5 off at q = 1e-6 and 1e-7 at 1e-5."""
    from scipy.integrate import quad
    integral, _ = quad(lambda x: -math.expm1(-x), 0.0, q, epsabs=0, epsrel=1e-13)
    # abs=0: pytest.approx's default 1e-12 would allow 2e-7 of the 5e-6 at q = 1e-5
    assert fr.shear_saturation(q) == pytest.approx(integral / q, rel=1e-10, abs=0)


def test_shear_direction_is_the_anisotropic_one_and_its_magnitude_the_saturation():
    """F = −N S(q) M² s/|M s| with q = |s| l/(K sqrt(v_r² + ε²)): the anisotropic direction,
    the patch-averaged magnitude. At v_r = 0.6, s = (0.03, −0.04): q = 0.05·4/0.6000833."""
    sx, sy, vr = 0.03, -0.04, 0.6
    q = 0.05 * L / (K * math.sqrt(vr**2 + EPS**2))
    direction = np.array(fr.anisotropic(sx, sy, N, MU, MUY, EPS))  # |s| > ε: full µN ellipse
    saturation = 1 - (1 - math.exp(-q)) / q
    np.testing.assert_allclose(fr.shear_displacement(sx, sy, vr, N, MU, MUY, K, L, EPS),
                               direction * saturation, rtol=1e-12)


def test_shear_slope_at_a_locked_wheel_uses_the_regularised_rolling_speed():
    """v_r = 0: the slope µN l/(2 K sqrt(0 + ε²)) = µN l/(2 K ε), finite."""
    s = 1e-7
    fx, _ = fr.shear_displacement(-s, 0.0, 0.0, N, MU, MUY, K, L, EPS)
    # q = 4e-5: relative error of the linear term q/3 ≈ 1.3e-5
    assert fx == pytest.approx(MU * N * L * s / (2 * K * EPS), rel=3e-5)


def test_smooth_sign_inside_the_band_is_the_cubic():
    """σ(v) = 1.5 u − 0.5 u³, u = v/ε: at u = ±0.5, ±0.6875; odd."""
    assert fr.smooth_sign(0.005, 0.01) == pytest.approx(0.6875, rel=1e-12)
    assert fr.smooth_sign(-0.005, 0.01) == pytest.approx(-0.6875, rel=1e-12)
    assert fr.smooth_sign(-0.5, 0.01) == -1.0
