"""Wheel normal loads: the thesis's static split (3.1.1) plus load transfer from acceleration.

Derivation (REP-103 body axes, CG origin, contact points ``(xᵢ, yᵢ, −h)``). The body keeps its
roll and pitch (it moves on a plane), so the moments of all forces about the CG's x and y axes
vanish and the normal loads balance the normal component of gravity. With ``A = ΣF/m`` the
contact (tyre) force per unit mass in body axes, ``A = v̇ + ω × v − g_B``::

    Σ Nᵢ        = −m g_z                         =: W_n
    Σ xᵢ Nᵢ     = −h m A_x   ⇒  N_f = (b W_n − h m A_x)/L,   N_r = (a W_n + h m A_x)/L
    Σ yᵢ Nᵢ     = −h m A_y   ⇒  N_left − N_right = −2 h m A_y / t

Four loads and three equations: the problem is statically indeterminate (thesis 3.1.1). We keep
the thesis's choice, the product of the front/rear and left/right fractions::

    N₁ = N_f f_L,  N₂ = N_f f_R,  N₃ = N_r f_L,  N₄ = N_r f_R,   f_{L,R} = ½ ∓ h m A_y / (t W_n)

At rest ``A = −g_B`` and these are the thesis's formulas for Z₁…Z₄; in motion ``A`` adds the
longitudinal and lateral load transfer. A negative value means that wheel has lifted off.
"""

from __future__ import annotations

import math

from ..vehicle import STANDARD_GRAVITY

TYRE_DEFLECTION = 0.002
"""``d_t``, m: tyre deflection under the mean static wheel load ``m g/4`` (the preset's
``patch_length`` assumes the same 2 mm). Used by :mod:`skidsteer.models.body3d`'s compliant
tyre and by the MuJoCo export's tyre slide joints (:func:`skidsteer.views.export.
suspension_slides`)."""

TYRE_DAMPING_RATIO = 0.3
"""ζ of a corner's vertical mode on the tyre at the static load (a rubber tyre's; chosen)."""


def tyre_spring(mass: float, deflection: float = TYRE_DEFLECTION,
                damping_ratio: float = TYRE_DAMPING_RATIO) -> tuple[float, float]:
    """``(k_t N/m, c_t N·s/m)``: one wheel's radial tyre stiffness and linear damping for a
    vehicle of ``mass`` (kg). ``k_t = (m/4) g / d_t`` deflects the tyre by ``deflection``
    under the mean static wheel load; ``c_t = 2 ζ √(k_t m/4)`` gives a corner (a quarter of
    the mass on one tyre) the damping ratio ``damping_ratio`` (the critical damping
    ``2√(k m)`` of a mass on a spring scaled by ζ)."""
    quarter = mass / 4
    k = quarter * STANDARD_GRAVITY / deflection
    return k, 2 * damping_ratio * math.sqrt(k * quarter)


def wheel_loads(m: float, a: float, b: float, track: float, h: float, gz: float,
                ax: float, ay: float) -> tuple[float, float, float, float]:
    """Normal loads N₁..N₄ (N; FL, FR, RL, RR), possibly negative (lift-off).

    Parameters
    ----------
    m, a, b, track, h : vehicle mass (kg) and geometry (m), see :class:`~skidsteer.vehicle.Geometry`.
    gz : body-z component of gravity, m/s² (negative when upright).
    ax, ay : tyre force per unit mass ``ΣF/m`` along body x and y, m/s².
    """
    wn = -m * gz
    wheelbase = a + b
    nf = (b * wn - h * m * ax) / wheelbase
    nr = (a * wn + h * m * ax) / wheelbase
    d = h * m * ay / (track * wn)
    fl, fr = 0.5 - d, 0.5 + d
    return (nf * fl, nf * fr, nr * fl, nr * fr)


def clip_liftoff(n: tuple[float, float, float, float]) -> tuple[float, float, float, float]:
    """Loads with lifted wheels set to zero and the total kept.

    The front/rear and left/right fractions of the product split are clipped to ``[0, 1]``:
    a lifting front axle hands its load to the rear one, as the body pivots on the axle that
    stays down. What the planar model cannot represent, the pitch or roll motion itself, is
    reported as lift-off instead.
    """
    n1, n2, n3, n4 = n
    if min(n1, n2, n3, n4) >= 0.0:
        return n  # nothing lifted: unchanged (no round-off that could break symmetry)
    total = n1 + n2 + n3 + n4
    if total <= 0.0:
        return (0.0, 0.0, 0.0, 0.0)
    front = min(max((n1 + n2) / total, 0.0), 1.0)
    left = min(max((n1 + n3) / total, 0.0), 1.0)
    return (total * front * left, total * front * (1 - left), total * (1 - front) * left,
            total * (1 - front) * (1 - left))


def static_loads(vehicle, terrain, heading: float) -> tuple[float, float, float, float]:
    """Loads N₁..N₄ (N) of the vehicle at rest on ``terrain`` at in-plane ``heading`` (rad)."""
    gx, gy, gz = terrain.gravity_body(heading, STANDARD_GRAVITY)
    g = vehicle.geometry
    return wheel_loads(vehicle.mass.mass, g.cg_to_front_axle, g.cg_to_rear_axle, g.track,
                       g.cg_height, gz, -gx, -gy)
