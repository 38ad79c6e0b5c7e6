"""Tyre–ground friction laws as pure functions of slip velocity.

The core model uses Coulomb friction ``F = −µ N sign(v)`` (thesis 3.1.2). Its sign function is
regularised below a velocity scale ``ε`` by the C¹ cubic :func:`smooth_sign`, which is exactly
±1 for ``|v| ≥ ε`` and odd, with slope ``3/(2ε)`` at zero. Unlike ``tanh`` or ``v/√(v²+ε²)``, it
reaches full friction at ``|v| = ε``, so any creep it allows under a sub-critical load stays
below ``ε``, where the stick model of :mod:`skidsteer.model` (Karnopp 1985) takes over and holds
the robot exactly.
"""

from __future__ import annotations


def smooth_sign(v: float, eps: float) -> float:
    """Regularised sign: ``1.5 s − 0.5 s³`` with ``s = v/ε`` for ``|v| < ε``, else ``sign(v)``."""
    if v >= eps:
        return 1.0
    if v <= -eps:
        return -1.0
    s = v / eps
    return 1.5 * s - 0.5 * s * s * s
