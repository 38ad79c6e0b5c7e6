"""Identification on synthetic lab data: known parameters in, noisy readings out, recovered?

The thesis example (tests/test_identify.py) was back-solved from the thesis's own results, so
it shows reproduction, not identification. Here a robot with known parameters is "measured"
by forward models of each chapter-2 experiment, derived below from first principles and
independent of :mod:`skidsteer.workflows.identify`'s code; every reading gets Gaussian noise of its
stated standard uncertainty, and :func:`skidsteer.workflows.identify.identify` must recover each
parameter to within its reported uncertainty.

Forward models (REP-103 body axes, CG origin, SI; ``g`` is standard gravity, which a spring
scale calibrated in kg assumes, so scale readings are masses):

* Hanging scale: the reading is ``m``.
* Axle scales: moments about the rear and the front contact line, ``W_f L = m b``,
  ``W_r L = m a``. Side scales, CG ``y`` left of the centreline: moments about the right
  wheels' plane, ``W_left t = m (t/2 + y)``, and ``W_right = m − W_left``.
* Tilt onto the left wheels until it balances: the pivot line lies ``e`` outboard of the
  left wheels' plane at ground level, ``d = t/2 − y + e`` horizontally from the CG and ``h``
  below it. The body balances when the CG is straight above the pivot line, i.e. when it
  has rolled by the angle the pivot→CG vector ``(−d, h)`` makes with the vertical:
  ``θ_left = atan2(d, h)``. Onto the right wheels, ``d = t/2 + y + e``.
* Rear axle raised by ``Δz`` (:func:`axle_raise_reading`): the rigid body is rotated by
  ``asin(Δz/L)`` and the front scale reading comes from moments about the rear contact.
* Compound pendulum (:func:`pendulum_period`): ``I_A θ̈ = −m g d sin θ`` about the pivot,
  ``I_A = I + m d²`` (parallel axes); the energy integral gives the exact period at
  amplitude ``θ0``, ``T = 4 sqrt(I_A/(m g d)) K(sin²(θ0/2))`` (Landau & Lifshitz,
  *Mechanics*, §11; ``K`` the complete elliptic integral, parameter ``k²``).
* 4-wire swing platform: the frame+platform (mass ``m_e``, CG ``d_e`` below the pivot,
  inertia ``I_e`` about its CG) and the body swing as one rigid compound pendulum, so
  ``I_A = I_e + m_e d_e² + I + m d²`` and ``m g d → g (m_e d_e + m d)`` in the same
  formula; the empty run alone gives the empty period.
* Trifilar platform (:func:`trifilar_period`): the energy integral of the full Lagrangian,
  platform lift and its kinetic energy included, by quadrature.
* Pulls: locked wheels break away at ``µ m g``; free wheels towed at constant speed need
  ``fr m g``.
"""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.special import ellipk

from skidsteer.vehicle import STANDARD_GRAVITY as G
from skidsteer.workflows import identify as ident

# A Pioneer-like robot with physically consistent inertias (each below the sum of the others)
TRUE = {
    "mass.mass": 35.8, "geometry.cg_to_front_axle": 0.138, "geometry.cg_to_rear_axle": 0.122,
    "CG lateral offset (+left)": -0.0075, "geometry.cg_height": 0.2413,
    "mass.ixx": 0.25, "mass.iyy": 0.30, "mass.izz": 0.45,
    "tyre.friction_coefficient": 0.5, "tyre.rolling_resistance": 0.04,
}
TRACK, RADIUS = 0.395, 0.1075
PIVOT_OUTBOARD, RAISE = 0.02, 0.10
# compound pendulum (ixx): CG 0.15 m below the pivot, swung to 10°
CP_D, CP_AMP = 0.15, math.radians(10.0)
# swing platform (iyy): empty assembly 10 kg, CG 0.5 m down, 0.4 kg·m² about its CG
SP_ME, SP_DE, SP_IE, SP_D, SP_AMP = 10.0, 0.5, 0.4, 0.35, math.radians(8.0)
# trifilar (izz): 5 kg platform of 0.15 kg·m², wires at 0.3 m radius, 1.5 m long, 6°
TF_MF, TF_IF, TF_R, TF_L, TF_AMP = 5.0, 0.15, 0.3, 1.5, math.radians(6.0)

DEG = 180.0 / math.pi
# standard uncertainties of the instruments (in the reading's unit)
SIGMA = {"scale": 0.2, "length": 0.001, "angle": 0.5, "period": 0.002, "amplitude": 1.0,
         "frame_mass": 0.05, "force": 1.0, "raise": 0.001}


def pendulum_period(inertia_about_pivot, m_g_d, amplitude):
    """Exact period of ``I_A θ̈ + m g d sin θ = 0`` released at rest from ``amplitude``."""
    return 4.0 * math.sqrt(inertia_about_pivot / m_g_d) * ellipk(math.sin(amplitude / 2) ** 2)


def trifilar_period(inertia, mass, radius, length, amplitude):
    """Exact period of a trifilar platform twisted to ``amplitude`` and released.

    Each wire (length ``L``) joins a top point and a platform point at radius ``R``, directly
    above each other at rest. Twisting by ``θ`` moves the lower end along the circle, a chord
    ``2R sin(θ/2)`` away horizontally, so the platform rises by
    ``z(θ) = L − sqrt(L² − 2R²(1 − cos θ))``. Energy: ``½ (I + M z'²) θ̇² + M g z(θ) =
    M g z(θ0)``, so a quarter period is ``∫₀^θ0 dθ sqrt((I + M z'²)/(2 M g (z(θ0) − z)))``,
    integrated with ``θ = θ0 sin φ`` to remove the end-point singularity.
    """
    def root(th):
        return math.sqrt(length**2 - 2 * radius**2 * (1 - math.cos(th)))

    def integrand(phi):
        # z(θ0) − z(θ) = 2R² (cos θ − cos θ0)/(root(θ) + root(θ0)), with cos θ − cos θ0 =
        # 2 sin((θ0 + θ)/2) sin((θ0 − θ)/2) and θ0 − θ = θ0 cos²φ/(1 + sin φ): no cancellation
        th = amplitude * math.sin(phi)
        gap = amplitude * math.cos(phi) ** 2 / (1 + math.sin(phi))
        drop = (4 * radius**2 * math.sin((amplitude + th) / 2) * math.sin(gap / 2)
                / (root(th) + root(amplitude)))
        if drop == 0.0:  # φ = π/2: the integrand's limit is finite and its weight cos φ zero
            return 0.0
        dz = radius**2 * math.sin(th) / root(th)
        return (math.sqrt((inertia + mass * dz**2) / (2 * mass * G * drop))
                * amplitude * math.cos(phi))

    quarter, _ = quad(integrand, 0.0, math.pi / 2, epsabs=0.0, epsrel=1e-12, limit=200)
    return 4.0 * quarter


def axle_raise_reading(m, a, b, h, r, raise_height):
    """Front axle scale reading with the rear wheels lifted by ``raise_height``.

    Side view, origin at the front wheel centre, x back, z up; the rear wheel centre is at
    ``(L, 0)`` and the CG at ``(a, h − r)`` before the body is rotated nose-down by
    ``θ = asin(Δz/L)`` about the front wheel centre. Wheels are round, so each contact is
    straight below its wheel centre: horizontal positions ``0`` (front contact),
    ``L cos θ`` (rear contact) and the rotated CG's ``x``. Moments about the rear contact:
    ``W_f' · L cos θ = m (L cos θ − x_cg)``.
    """
    wheelbase = a + b
    th = math.asin(raise_height / wheelbase)
    c, s = math.cos(th), math.sin(th)
    x_rear = wheelbase * c
    # the rotation taking the rear centre (L, 0) to (L cos θ, L sin θ) takes (x, z) to
    # (x cos θ − z sin θ, x sin θ + z cos θ): the CG, above the wheel centres, moves forward
    x_cg = c * a - s * (h - r)
    return m * (x_rear - x_cg) / x_rear


@functools.cache
def true_readings() -> dict[str, tuple[float, str, float]]:
    """Noise-free readings ``path -> (value, unit, sigma)`` of every experiment."""
    m, a, b = TRUE["mass.mass"], TRUE["geometry.cg_to_front_axle"], TRUE["geometry.cg_to_rear_axle"]
    y, h = TRUE["CG lateral offset (+left)"], TRUE["geometry.cg_height"]
    L = a + b
    s = SIGMA
    left = m * (0.5 + y / TRACK)
    d_left, d_right = TRACK / 2 - y + PIVOT_OUTBOARD, TRACK / 2 + y + PIVOT_OUTBOARD
    ixx, iyy, izz = TRUE["mass.ixx"], TRUE["mass.iyy"], TRUE["mass.izz"]
    sp_empty_pivot = SP_IE + SP_ME * SP_DE**2
    return {
        "mass.hanging_scale": (m, "kg", s["scale"]),
        "wheel_scales.front_axle": (m * b / L, "kg", s["scale"]),
        "wheel_scales.rear_axle": (m * a / L, "kg", s["scale"]),
        "wheel_scales.left_side": (left, "kg", s["scale"]),
        "wheel_scales.right_side": (m - left, "kg", s["scale"]),
        "geometry.wheelbase": (L, "m", s["length"]),
        "geometry.track": (TRACK, "m", s["length"]),
        "cg_height.tilt.angle_left": (math.atan2(d_left, h) * DEG, "deg", s["angle"]),
        "cg_height.tilt.angle_right": (math.atan2(d_right, h) * DEG, "deg", s["angle"]),
        "cg_height.tilt.pivot_outboard": (PIVOT_OUTBOARD, "m", s["length"]),
        "cg_height.axle_raise.raise_height": (RAISE, "m", s["raise"]),
        "cg_height.axle_raise.front_axle_raised": (
            axle_raise_reading(m, a, b, h, RADIUS, RAISE), "kg", s["scale"]),
        "inertia.ixx.period": (pendulum_period(ixx + m * CP_D**2, m * G * CP_D, CP_AMP), "s",
                               s["period"]),
        "inertia.ixx.amplitude": (CP_AMP * DEG, "deg", s["amplitude"]),
        "inertia.ixx.pivot_distance": (CP_D, "m", s["length"]),
        "inertia.iyy.period": (pendulum_period(sp_empty_pivot + iyy + m * SP_D**2,
                                               G * (SP_ME * SP_DE + m * SP_D), SP_AMP), "s",
                               s["period"]),
        "inertia.iyy.amplitude": (SP_AMP * DEG, "deg", s["amplitude"]),
        "inertia.iyy.empty_period": (pendulum_period(sp_empty_pivot, G * SP_ME * SP_DE, SP_AMP),
                                     "s", s["period"]),
        "inertia.iyy.empty_amplitude": (SP_AMP * DEG, "deg", s["amplitude"]),
        "inertia.iyy.empty_mass": (SP_ME, "kg", s["frame_mass"]),
        "inertia.iyy.empty_pivot_distance": (SP_DE, "m", s["length"]),
        "inertia.iyy.pivot_distance": (SP_D, "m", s["length"]),
        "inertia.izz.period": (trifilar_period(TF_IF + izz, TF_MF + m, TF_R, TF_L, TF_AMP), "s",
                               s["period"]),
        "inertia.izz.amplitude": (TF_AMP * DEG, "deg", s["amplitude"]),
        "inertia.izz.empty_period": (trifilar_period(TF_IF, TF_MF, TF_R, TF_L, TF_AMP), "s",
                                     s["period"]),
        "inertia.izz.empty_amplitude": (TF_AMP * DEG, "deg", s["amplitude"]),
        "inertia.izz.frame_mass": (TF_MF, "kg", s["frame_mass"]),
        "inertia.izz.radius": (TF_R, "m", s["length"]),
        "inertia.izz.length": (TF_L, "m", s["length"]),
        "tyre.breakaway_pull": (TRUE["tyre.friction_coefficient"] * m * G, "N", s["force"]),
        "tyre.rolling_pull": (TRUE["tyre.rolling_resistance"] * m * G, "N", s["force"] / 4),
    }


def experiments(rng: np.random.Generator | None) -> dict:
    """An experiments table of :func:`true_readings`, each drawn from N(value, sigma²)
    (``rng=None``: the noise-free values)."""
    data: dict = {
        "name": "synthetic",
        "geometry": {"wheel_radius": {"value": RADIUS, "unit": "m"},
                     "wheel_width": {"value": 0.075, "unit": "m"},
                     "body_length": {"value": 0.5, "unit": "m"},
                     "body_width": {"value": 0.49, "unit": "m"},
                     "body_height": {"value": 0.26, "unit": "m"}},
        "inertia": {"ixx": {"method": "compound_pendulum"}, "iyy": {"method": "swing_platform"},
                    "izz": {"method": "trifilar"}},
        "drive": {"max_side_torque": {"value": 10.0, "unit": "N*m"},
                  "no_load_speed": {"value": 1.0, "unit": "m/s"}},
    }
    for path, (value, unit, sigma) in true_readings().items():
        noisy = value if rng is None else value + sigma * rng.standard_normal()
        node = data
        *parents, leaf = path.split(".")
        for key in parents:
            node = node.setdefault(key, {})
        node[leaf] = {"value": float(noisy), "unit": unit, "sigma": sigma}
    return data


def normalised_errors(rows) -> dict[str, float]:
    """(identified − true)/(reported sigma) for each parameter with a known true value."""
    by_name = {r.name: r for r in rows}
    return {k: (by_name[k].value - v) / by_name[k].sigma for k, v in TRUE.items()}


def test_noise_free_readings_give_back_the_true_parameters():
    """Without noise only the models' approximations remain: the amplitude series (below
    1e-7 at 10°) and the trifilar correction (O(θ0⁴) ≈ 1e-4 relative in T at 6°, so ~3e-4
    of izz's 0.6 kg·m² suspended), far inside every sigma. 0.05 sigma bounds them all."""
    _, rows, _ = ident.identify(experiments(None))
    z = normalised_errors(rows)
    assert max(abs(v) for v in z.values()) < 0.05, z


def test_one_noisy_draw_is_recovered_within_three_sigma():
    """A single seeded draw: every parameter within ±3 of its reported sigma (a correct
    sigma leaves each outside with probability 0.27 %)."""
    vehicle, rows, _ = ident.identify(experiments(np.random.default_rng(2024)))
    z = normalised_errors(rows)
    assert all(abs(v) < 3.0 for v in z.values()), z
    # and the vehicle carries the combined estimates
    by_name = {r.name: r.value for r in rows}
    assert vehicle.mass.izz == by_name["mass.izz"]
    assert vehicle.geometry.cg_height == by_name["geometry.cg_height"]


DRAWS = 200


@functools.cache
def many_draws() -> dict[str, np.ndarray]:
    rng = np.random.default_rng(15)
    zs = [normalised_errors(ident.identify(experiments(rng))[1]) for _ in range(DRAWS)]
    return {k: np.array([z[k] for z in zs]) for k in TRUE}


@pytest.mark.parametrize("name", list(TRUE))
def test_normalised_errors_over_many_draws_are_standard_normal(name):
    """Over 200 seeded draws, (estimate − true)/sigma should be N(0, 1) if the estimator is
    unbiased and first-order propagation gives its uncertainty. The sample mean's standard
    error is 1/sqrt(200) = 0.071 and the sample standard deviation's 1/sqrt(400) = 0.05; the
    bounds are four of those (a wrong formula shifts the mean by many sigma; a sigma off by
    a factor 1.25 either way moves the spread out of [0.8, 1.2])."""
    z = many_draws()[name]
    assert abs(z.mean()) < 4 / math.sqrt(DRAWS), (z.mean(), z.std(ddof=1))
    assert 1 - 4 / math.sqrt(2 * DRAWS) < z.std(ddof=1) < 1 + 4 / math.sqrt(2 * DRAWS)


def test_three_sigma_outliers_are_as_rare_as_for_a_normal():
    """All 2000 normalised errors: a normal puts 0.27 % (5.4 expected) beyond ±3; 15 or
    more would have probability below 1e-3 (Poisson, mean 5.4)."""
    z = np.concatenate(list(many_draws().values()))
    assert np.count_nonzero(np.abs(z) > 3.0) < 15
