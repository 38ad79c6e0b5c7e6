"""Closed-form checks of every friction law (issue 4)."""

import math

import numpy as np
import pytest

from skidsteer import friction as fr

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
