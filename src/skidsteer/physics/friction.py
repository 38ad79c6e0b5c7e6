"""Tyre–ground friction laws as pure functions of a contact's slip velocity and normal load.

Slip velocity ``s = (s_x, s_y)`` (m/s, body axes) is the velocity of the ground contact point
of the wheel relative to the wheel's surface: ``s_x = v_x − ω r``, ``s_y = v_y``. Every law
returns the tyre force ``F`` (N, body axes) on the robot; it opposes the slip (``F·s ≤ 0``, so
friction never adds energy) and vanishes without slip.

Laws:

* :func:`smooth_sign` — the regularised sign of the thesis's Coulomb model (chapter 3).
* :func:`friction_circle` — regularised Coulomb with one isotropic budget ``µN`` shared by
  the longitudinal and lateral directions: ``F = −µ N σ(|s|) s/|s|``.
* :func:`anisotropic` — elliptic Coulomb with coefficients ``µx``, ``µy``: the force set is
  the ellipse ``(Fx/µx)² + (Fy/µy)² ≤ N²`` and maximum dissipation puts the force at
  ``F = −N σ(|s|) M² s / |M s|``, ``M = diag(µx, µy)`` (Goyal, Ruina & Papadopoulos 1991).
  A wheel dragged sideways gives ``µy N``, lengthwise ``µx N``.
* :func:`shear_displacement` — Wong & Chiang (2001), applied to skid-steered wheels by Yu,
  Chuy, Collins & Hollis (IEEE T-RO 26(2), 2010): shear stress ``τ = p µ (1 − e^(−j/K))`` with
  shear displacement ``j``. Derivation: a tread element entering the patch of length ``l`` at
  rolling speed ``v_r = |ω r|`` has slipped ``j = |s| x / v_r`` after travelling ``x``;
  with uniform pressure ``p = N/(l b)``::

      F = µN (1/l) ∫₀ˡ (1 − e^(−|s| x/(K v_r))) dx = µN (1 − (1 − e^(−q))/q),  q = |s| l/(K v_r)

  so ``F → µN`` at large slip and ``F ≈ µN q/2 = µN l |s| / (2 K v_r)`` at small slip: linear,
  with slope ``µ N l/(2 K v_r)``. The rolling speed is regularised as ``√(v_r² + v_min²)``
  (:data:`SHEAR_MIN_ROLLING_SPEED`, 1 cm/s) so a locked or barely rolling wheel still has a
  finite slope: the law itself is undefined at ``v_r = 0`` (the slip distance over the patch
  diverges), so this is a modelling choice, kept apart from the sign-smoothing band ``ε``. Anisotropy as in
  :func:`anisotropic`.

``σ`` is :func:`smooth_sign` of the slip speed: exactly 1 above ``ε``.
"""

from __future__ import annotations

import math

SHEAR_MIN_ROLLING_SPEED = 0.01
"""``v_min``, m/s: rolling speed below which the shear-displacement law's patch is treated as
rolling at ``v_min`` (module docstring)."""


def _norm(x: float, y: float) -> float:
    """``√(x² + y²)``: ``math.hypot`` without its overflow guard, six times cheaper compiled
    (slips and friction-weighted slips are far inside ``1e±150`` m/s, where the squares
    neither overflow nor underflow to a different force)."""
    return math.sqrt(x * x + y * y)


def smooth_sign(v: float, eps: float) -> float:
    """Regularised sign: ``1.5 s − 0.5 s³`` with ``s = v/ε`` for ``|v| < ε``, else ``sign(v)``.

    C¹, odd, slope ``3/(2ε)`` at zero, and exactly ±1 for ``|v| ≥ ε``, so any creep it allows
    under a sub-critical load stays below ``ε``, where the stick model of
    :mod:`skidsteer.physics.contact` (Karnopp 1985) takes over.
    """
    if v >= eps:
        return 1.0
    if v <= -eps:
        return -1.0
    s = v / eps
    return 1.5 * s - 0.5 * s * s * s


def friction_circle(sx: float, sy: float, n: float, mu: float,
                    eps: float) -> tuple[float, float]:
    """Isotropic regularised Coulomb force (N) for slip (sx, sy) m/s under load ``n`` N."""
    speed = _norm(sx, sy)
    if speed == 0.0:
        return 0.0, 0.0
    k = -mu * n * smooth_sign(speed, eps) / speed
    return k * sx, k * sy


def anisotropic(sx: float, sy: float, n: float, mux: float, muy: float,
                eps: float) -> tuple[float, float]:
    """Elliptic Coulomb force (N): ``−N σ(|s|) M² s/|M s|``, ``M = diag(µx, µy)``."""
    ms = _norm(mux * sx, muy * sy)
    if ms == 0.0:
        return 0.0, 0.0
    k = -n * smooth_sign(_norm(sx, sy), eps) / ms
    return k * mux * mux * sx, k * muy * muy * sy


def shear_saturation(q: float) -> float:
    """``1 − (1 − e^(−q))/q``: the patch-averaged shear-stress fraction, q ≥ 0.

    Below ``q = 1e-3`` its series ``q/2 − q²/6 + q³/24 − …`` (from ``e^(−q)``'s), whose first
    omitted term ``q⁴/120`` is under 2e-11 of the sum there; the closed form cancels ``1 −
    e^(−q) ≈ q`` against 1 and loses about ``2e-16/q²`` relatively (6e-11 at 1e-3, 3e-5 at
    1e-6, where the former cut to ``q/2`` was).
    """
    if q < 1e-3:
        return q * (0.5 - q * (1.0 / 6.0 - q / 24.0))
    return 1.0 - (1.0 - math.exp(-q)) / q


def shear_displacement(sx: float, sy: float, rolling_speed: float, n: float, mux: float,
                       muy: float, modulus: float, patch: float,
                       eps: float) -> tuple[float, float]:
    """Wong–Chiang shear-displacement force (N), anisotropic; see the module docstring.

    ``rolling_speed`` is the wheel's rim speed ``ω r`` (m/s), ``modulus`` ``K`` and ``patch``
    ``l`` in m.
    """
    speed = _norm(sx, sy)
    ms = _norm(mux * sx, muy * sy)
    if ms == 0.0:
        return 0.0, 0.0
    v_min = SHEAR_MIN_ROLLING_SPEED
    q = speed * patch / (modulus * math.sqrt(rolling_speed * rolling_speed + v_min * v_min))
    k = -n * shear_saturation(q) / ms
    return k * mux * mux * sx, k * muy * muy * sy
