"""The formulas of the thesis's lab experiments (chapter 2), one function each: mass (2.1),
the centre of gravity (2.1.1 and the tilt test of 2.1), moments of inertia from pendulums (2.2)
and tyre–ground coefficients from pull tests (2.3).

SI in and out, array-friendly (NumPy broadcasting), so that the same code serves the nominal
value, the numerical derivatives and Monte Carlo samples of
:func:`skidsteer.workflows.identify.identify`, which turns a file of readings into a vehicle.
Frames: the vehicle file's body axes (REP-103: x forward, y left, z up, origin at the CG);
lateral CG offsets are positive to the left; moments of inertia are about axes through the CG
parallel to body x (``ixx``), y (``iyy``) and z (``izz``).
"""

from __future__ import annotations

import math

import numpy as np

from ..vehicle import STANDARD_GRAVITY

G = STANDARD_GRAVITY
FOUR_PI2 = 4.0 * math.pi**2

# --------------------------------------------------------------------------------------------
# mass (thesis 2.1, 2.1.1)


def mass_from_hanging_scale(reading, tare=0.0):
    """Mass from a spring scale the robot hangs from (thesis 2.1, figure 2.2).

    ``m = reading − tare``. A spring scale is calibrated in mass units under standard gravity,
    so its reading *is* the mass; ``tare`` is what the scale shows with the sling alone.

    Parameters
    ----------
    reading, tare : float or ndarray
        Scale readings, kg.

    Returns
    -------
    float or ndarray
        Mass, kg.
    """
    return reading - tare


def mass_from_wheel_scales(*readings):
    """Mass as the sum of the scale readings under the wheels, axles or sides (thesis 2.1.1).

    ``m = Σ W_i``: in static equilibrium on level ground the supports carry the whole weight.
    The thesis uses it to check the hanging-scale value (37 + 42 = 38 + 41 = 79 lb).

    Parameters
    ----------
    *readings : float or ndarray
        Scale readings, kg.

    Returns
    -------
    float or ndarray
        Mass, kg.
    """
    return sum(readings)


def agreement_warning(what, first, second, unit, coverage=2.0):
    """Warning text when two estimates of one quantity disagree, else ``None``.

    Two independent estimates ``x1 ± s1`` and ``x2 ± s2`` agree when
    ``|x1 − x2| ≤ k sqrt(s1² + s2²)``: the difference's combined standard uncertainty times a
    coverage factor ``k`` (GUM, JCGM 100:2008, 6.2; ``k = 2`` is about 95 % for normal errors).

    Parameters
    ----------
    what : str
        Name of the quantity, for the message.
    first, second : tuple of (str, float, float)
        ``(label, value, sigma)`` of each estimate, SI.
    unit : str
        SI unit of the values, for the message.
    coverage : float
        ``k``.

    Returns
    -------
    str or None
    """
    (l1, x1, s1), (l2, x2, s2) = first, second
    limit = coverage * math.hypot(s1, s2)
    diff = abs(x1 - x2)
    if diff <= limit:
        return None
    return (f"{what}: {l1} gives {x1:.5g} {unit}, {l2} gives {x2:.5g} {unit}; they differ by "
            f"{diff:.3g} {unit}, more than their combined uncertainty "
            f"{coverage:g}·sqrt(s1² + s2²) = {limit:.3g} {unit}")


# --------------------------------------------------------------------------------------------
# centre of gravity (thesis 2.1, 2.1.1)


def cg_longitudinal(wheelbase, front, rear):
    """CG position along the wheelbase from axle scale readings (thesis 2.1.1, figure 2.4).

    Moments about the CG of the two axle reactions balance: ``a W_front = b W_rear`` with
    ``a + b = L``, hence ``a = L W_rear / (W_front + W_rear)`` and ``b = L − a``. The ratio uses
    the scale readings only, so a common calibration error of the scales cancels.
    Thesis: 37 lb front, 42 lb rear, L = 0.26 m give a = 0.138 m, b = 0.122 m.

    Parameters
    ----------
    wheelbase : float or ndarray
        ``L``, distance between the axles, m.
    front, rear : float or ndarray
        Scale readings under the front and the rear axle (any one unit, e.g. kg).

    Returns
    -------
    a, b : float or ndarray
        Distance from the CG forward to the front axle and back to the rear axle, m.
    """
    a = wheelbase * rear / (front + rear)
    return a, wheelbase - a


def cg_lateral(track, left, right):
    """CG position across the track from side scale readings (thesis 2.1.1).

    As for :func:`cg_longitudinal`: ``y_left W_left = y_right W_right``, ``y_left + y_right = t``,
    so ``y_left = t W_right / W`` (distance from the left wheels' centre plane) and
    ``y_right = t W_left / W``. The offset from the centreline, positive to the left (REP-103),
    is ``y = t/2 − y_left = t (W_left − W_right) / (2 W)``.
    Thesis: 38 lb left, 41 lb right, t = 0.395 m give 20.5 cm and 19 cm from the sides.

    Parameters
    ----------
    track : float or ndarray
        ``t``, m.
    left, right : float or ndarray
        Scale readings under the left and the right wheels (any one unit).

    Returns
    -------
    y_left, y_right, y : float or ndarray
        Distances of the CG from the left and right wheel planes, and its offset from the
        centreline (+left), m.
    """
    total = left + right
    y_left = track * right / total
    return y_left, track * left / total, track / 2 - y_left


def cg_height_tilt(pivot_distance, angle):
    """CG height from the tilt test (thesis 2.1, figure 2.5).

    The robot is rolled onto the wheels of one side until it balances: at that angle the CG
    lies vertically above the line about which it pivots. Derivation, in the body's y–z plane
    with the CG at height ``h`` and the pivot line at lateral distance ``d`` from the CG, at
    ground level (``d`` = distance from the CG to the wheels' centre plane plus how far
    outboard of that plane the tyre edge it rests on lies): the vector from the pivot to the CG
    is ``(−d, h)`` in body axes. Rolling the body by ``θ`` about the pivot turns that vector by
    ``θ``; it points straight up when ``θ`` equals its angle from the body's z axis,
    ``atan(d / h)``. Hence ``tan θ = d / h`` and

    ``h = d / tan θ``.

    Parameters
    ----------
    pivot_distance : float or ndarray
        ``d``, m.
    angle : float or ndarray
        ``θ``, roll angle of the body at the balance point, rad (0 < θ < π/2).

    Returns
    -------
    float or ndarray
        ``h``, height of the CG above the ground plane with the robot level, m.
    """
    return pivot_distance / np.tan(angle)


def cg_height_axle_raise(wheelbase, wheel_radius, raise_height, front, front_raised, total):
    """CG height from weighing the front axle with the rear axle raised.

    Standard method (T. D. Gillespie, *Fundamentals of Vehicle Dynamics*, SAE 1992, ch. 2;
    SAE J874). Derivation: raising the rear axle by ``Δz`` pitches the body by ``θ`` with
    ``sin θ = Δz / L``. Take axes with the origin at the front wheel centre, x back along the
    line of the wheel centres, z perpendicular to it; the CG is at ``(a, h − r)``. The wheels
    are round, so each contact point stays directly below its wheel centre; horizontally the
    front contact is at 0, the rear at ``L cos θ``, the CG at ``a cos θ − (h − r) sin θ``.
    Moments about the rear contact: ``W_f' L cos θ = W (b cos θ + (h − r) sin θ)``. Level,
    ``W_f = W b / L``; subtracting,

    ``h = r + L (W_f' − W_f) / (W tan θ)``.

    Parameters
    ----------
    wheelbase : float or ndarray
        ``L``, m.
    wheel_radius : float or ndarray
        ``r``, loaded wheel radius (height of the wheel centres above the ground), m.
    raise_height : float or ndarray
        ``Δz``, how far the rear wheels are lifted, m (``Δz < L``).
    front, front_raised : float or ndarray
        ``W_f``, ``W_f'``: front axle scale readings level and with the rear raised (one unit).
    total : float or ndarray
        ``W``: total reading (same unit).

    Returns
    -------
    float or ndarray
        ``h``, m.
    """
    theta = np.arcsin(raise_height / wheelbase)
    return wheel_radius + wheelbase * (front_raised - front) / (total * np.tan(theta))


# --------------------------------------------------------------------------------------------
# moments of inertia (thesis 2.2)


def amplitude_factor(amplitude):
    """Ratio of a pendulum's period at amplitude ``θ0`` to its small-angle period.

    For ``I θ̈ + m g d sin θ = 0`` the period is ``T = T0 · 2 K(sin(θ0/2)) / π`` with ``K``
    the complete elliptic integral of the first kind, whose series is
    ``T / T0 = 1 + θ0²/16 + 11 θ0⁴/3072 + 173 θ0⁶/737280 + …`` (e.g. L. D. Landau,
    E. M. Lifshitz, *Mechanics*, §11, problem 1). Three terms are used: at 30° the first
    omitted one is below 1e-7.

    Parameters
    ----------
    amplitude : float or ndarray
        ``θ0``, rad.

    Returns
    -------
    float or ndarray
        ``T / T0``.
    """
    a2 = np.square(amplitude)
    return 1.0 + a2 / 16.0 + 11.0 * a2**2 / 3072.0 + 173.0 * a2**3 / 737280.0


def small_angle_period(period, amplitude):
    """Small-angle period ``T0 = T / (T/T0)(θ0)`` of a (compound) pendulum, s.

    Inverts :func:`amplitude_factor`: the period measured when swinging at amplitude
    ``θ0`` (rad) is longer than the small-angle one the formulas below assume.
    """
    return period / amplitude_factor(amplitude)


def pivot_inertia(period, mass, pivot_distance):
    """Moment of inertia about the pivot of a compound pendulum (thesis 2.2).

    ``I_A θ̈ + m g d sin θ = 0``; small angles give ``T = 2π sqrt(I_A / (m g d))``, so

    ``I_A = T² m g d / (4π²)``.

    Parameters
    ----------
    period : float or ndarray
        Small-angle period ``T``, s.
    mass : float or ndarray
        ``m``, kg.
    pivot_distance : float or ndarray
        ``d``, pivot axis to CG, m.

    Returns
    -------
    float or ndarray
        ``I_A``, kg·m².
    """
    return np.square(period) * mass * G * pivot_distance / FOUR_PI2


def compound_pendulum_inertia(period, mass, pivot_distance):
    """Inertia about the CG of a body swung as a compound pendulum (thesis 2.2, figure 2.6).

    :func:`pivot_inertia` then the parallel-axis theorem: ``I = T² m g d / (4π²) − m d²``,
    about the axis through the CG parallel to the pivot axis, kg·m².
    """
    return pivot_inertia(period, mass, pivot_distance) - mass * np.square(pivot_distance)


def swing_platform_inertia(period, empty_period, mass, empty_mass, pivot_distance,
                           empty_pivot_distance):
    """Inertia about its CG of a body on a 4-wire swinging platform (thesis 2.2, figure 2.7).

    Model: the frame hangs from a pivot at the top and carries a platform on four taut wires;
    frame, wires and platform swing as one rigid compound pendulum about the pivot (the
    thesis: "rotating about the pivot at the top of the setup"). A rigid assembly's inertia
    about the pivot is the sum of its parts', so with the empty assembly (mass ``m_e``, CG at
    ``d_e`` below the pivot, period ``T_e``) and the body (``m``, CG at ``d``):

    ``I = g/(4π²) [T² (m_e d_e + m d) − T_e² m_e d_e] − m d²``

    (the loaded assembly's ``m g d`` is ``g (m_e d_e + m d)``). All periods small-angle, s;
    masses kg; distances m; result kg·m².

    Note the conditioning: ``I`` is a small difference of large terms when ``d`` is much
    larger than the body's radius of gyration, so it is sensitive to the periods and to ``d``.
    """
    loaded = np.square(period) * (empty_mass * empty_pivot_distance + mass * pivot_distance)
    empty = np.square(empty_period) * empty_mass * empty_pivot_distance
    return G * (loaded - empty) / FOUR_PI2 - mass * np.square(pivot_distance)


def trifilar_inertia(period, mass, radius, length):
    """Inertia about the vertical axis of a trifilar (three-wire) torsion pendulum (thesis 2.2).

    Three vertical wires of length ``L`` at radius ``R`` carry the weight ``W = m g``, ``W/3``
    each. Twisting the platform by ``θ`` tilts each wire by ``R θ / L``, giving a restoring
    moment ``3 (W/3) (R θ / L) R = W R² θ / L``: stiffness ``W R² / L`` (thesis 2.2), so
    ``T = 2π sqrt(I L / (W R²))`` and

    ``I = W R² T² / (4π² L) = m g R² T² / (4π² L)``.

    Parameters
    ----------
    period : float or ndarray
        Small-angle period, s (see :func:`trifilar_small_angle_period`).
    mass : float or ndarray
        Total suspended mass, kg.
    radius, length : float or ndarray
        ``R``, ``L``, m.

    Returns
    -------
    float or ndarray
        Inertia of everything suspended, about the pendulum's axis, kg·m².
    """
    return mass * G * np.square(radius * period) / (FOUR_PI2 * length)


def trifilar_body_inertia(period, empty_period, mass, frame_mass, radius, length):
    """Inertia of a body on a trifilar platform, empty platform subtracted (thesis 2.2).

    ``I = g R² / (4π² L) · ((m + m_f) T² − m_f T_e²)``, the body's CG on the axis. Periods
    small-angle (s), masses kg, lengths m, result kg·m².
    """
    return (trifilar_inertia(period, mass + frame_mass, radius, length)
            - trifilar_inertia(empty_period, frame_mass, radius, length))


def trifilar_small_angle_period(period, amplitude, radius, length):
    """Small-angle period of a trifilar pendulum measured at amplitude ``θ0``, s.

    Derivation (Lagrange; wires vertical at rest, equal radius ``R`` top and bottom): twisting
    by ``θ`` lifts the platform by ``z(θ) = L − sqrt(L² − 2R²(1 − cos θ))``, so
    ``V = m g z`` and ``T_kin = ½ (I + m z'²) θ̇²``. Expanding,
    ``V = ½ K θ² (1 + ν θ²)`` with ``K = m g R²/L``, ``ν = −1/12 + R²/(4L²)``, and
    ``I + m z'² = I (1 + μ θ²)`` with ``μ = m R⁴/(I L²) = 4π² R²/(g L T0²)``. The period of
    such an oscillator is ``T = T0 (1 + (μ/4 − 3ν/4) θ0²) + O(θ0⁴)`` (Lindstedt–Poincaré for
    the ``ν`` term, the energy integral for ``μ``), i.e.

    ``T = T0 (1 + c θ0²) + q / T0`` with ``c = 1/16 − 3R²/(16L²)``, ``q = π² R² θ0² / (g L)``,

    a quadratic in ``T0`` whose positive root is returned. For ``R ≪ L`` and no platform lift
    this reduces to the pendulum's ``1 + θ0²/16``.

    Parameters
    ----------
    period : float or ndarray
        Measured period ``T``, s.
    amplitude : float or ndarray
        ``θ0``, rad.
    radius, length : float or ndarray
        ``R``, ``L``, m.

    Returns
    -------
    float or ndarray
        ``T0``, s.
    """
    a2 = np.square(amplitude)
    c = 1.0 + a2 * (1.0 / 16.0 - 3.0 * np.square(radius / length) / 16.0)
    q = math.pi**2 * np.square(radius) * a2 / (G * length)
    return (period + np.sqrt(np.square(period) - 4.0 * c * q)) / (2.0 * c)


# --------------------------------------------------------------------------------------------
# tyre–ground coefficients (thesis 2.3)


def friction_coefficient(pull, normal_force):
    """Coulomb friction coefficient from a breakaway pull (thesis 2.3, figure 2.10).

    Wheels locked, the robot is pulled horizontally; the force at the instant it starts to
    slide is the friction force: ``µ = F / N``, with ``N = m g`` on level ground.

    Parameters
    ----------
    pull, normal_force : float or ndarray
        ``F`` and ``N``, N.

    Returns
    -------
    float or ndarray
        ``µ``, dimensionless.
    """
    return pull / normal_force


def rolling_resistance_coefficient(pull, normal_force):
    """Rolling-resistance coefficient from a constant-speed pull (thesis 2.3).

    Wheels free, the robot is towed slowly at constant speed with a spring balance, so the
    pull balances the rolling resistance: ``fr = F / N``, ``N = m g``. Forces in N.
    """
    return pull / normal_force


__all__ = ["agreement_warning", "amplitude_factor", "cg_height_axle_raise", "cg_height_tilt", "cg_lateral", "cg_longitudinal", "compound_pendulum_inertia", "friction_coefficient", "mass_from_hanging_scale", "mass_from_wheel_scales", "pivot_inertia", "rolling_resistance_coefficient", "small_angle_period", "swing_platform_inertia", "trifilar_body_inertia", "trifilar_inertia", "trifilar_small_angle_period"]
