"""Numerical settings of the contact models (not physical parameters)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..vehicle import ParameterError


@dataclass(frozen=True)
class ModelOptions:
    """Numerical settings of the ``coulomb`` and ``slip`` models.

    Attributes
    ----------
    slip_velocity : float or None
        ``ε``, m/s: below it Coulomb's sign is smoothed and the stick test applies
        (:mod:`skidsteer.physics.contact`). None takes the model's default: 1 cm/s for ``coulomb``,
        the vehicle's ``[contact] slip_velocity`` for ``slip``. Published results must not move
        when it is divided by 10 (``tests/test_contact_physics.py``).
    stick_time_constant : float
        ``τ_s``, s: while stuck, residual slip decays as ``e^(−t/τ_s)``.
    load_iterations : int
        Most passes of the load ↔ force solve while sliding (Newton steps on the product
        split, :func:`skidsteer.physics.contact.dynamics`); it stops once the tyre force per unit mass
        is consistent to 1e-12 g.
    """

    slip_velocity: float | None = None
    stick_time_constant: float = 0.02
    load_iterations: int = 60

    def __post_init__(self) -> None:
        names = ("stick_time_constant",) + (("slip_velocity",) if self.slip_velocity is not None
                                            else ())
        for n in names:
            v = getattr(self, n)
            if isinstance(v, bool) or not (isinstance(v, (int, float)) and math.isfinite(v)
                                           and v > 0):
                raise ParameterError(f"options.{n} = {v!r}: must be a positive finite number")
        if isinstance(self.load_iterations, bool) or not (
                isinstance(self.load_iterations, int) and self.load_iterations >= 1):
            raise ParameterError(
                f"options.load_iterations = {self.load_iterations!r}: must be an integer >= 1")
