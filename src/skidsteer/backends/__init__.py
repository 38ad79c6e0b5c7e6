"""Backends: each runs any :class:`~skidsteer.models.base.Model` over a prepared run.

* :mod:`.scipy` — the reference: the model's pure-Python ``rhs`` through
  ``scipy.integrate.solve_ivp`` (or fixed-step RK4).
* :mod:`.compiled` — the same ``rhs`` compiled with numba, with compiled integrators
  (optional extra ``skidsteer[fast]``).
* MuJoCo (:mod:`skidsteer.backends.mujoco`) — a multibody model generated from the vehicle.

Here: their names, the error type and the choices made before a run (method, evaluation cap),
importing no numpy, so that ``skidsteer run --help`` starts at once; the output time grid and
the assembly of a :class:`~skidsteer.trajectory.Trajectory` are in :mod:`.common`.
"""

from __future__ import annotations

import math

BACKENDS = ("scipy", "compiled", "mujoco")
"""Every backend, the reference first."""

ODE_BACKENDS = ("scipy", "compiled")
"""The backends that integrate the model's own equations (MuJoCo integrates its multibody
model): those a fit may run, since only they are the model being fitted."""


class SimulationError(RuntimeError):
    """The integration failed: solver error, non-finite values, or a stalled solver."""


STIFF_METHODS = ("LSODA", "Radau", "BDF")
"""scipy's stiff methods."""


def fastest_backend() -> str:
    """``"compiled"`` where numba is installed (extra ``skidsteer[fast]``: the same model
    equations, about 40× faster on a BorealTC replay window once compiled), else the
    ``"scipy"`` reference: the default of the drive-log replay and the Gymnasium plant."""
    import importlib.util

    return "compiled" if importlib.util.find_spec("numba") is not None else "scipy"


def compiled_method(scipy_method: str) -> str:
    """The compiled backend's counterpart of a model's default scipy method
    (``Model.method_for``): its Rosenbrock method ``"ROS"`` for a stiff one, Octave's
    ``"ode45"`` for ``"ode45"`` (both backends run it), else RK45."""
    if scipy_method == "ode45":
        return "ode45"
    return "ROS" if scipy_method in STIFF_METHODS else "RK45"


def evaluation_cap(duration: float, max_evaluations: int | None, model=None) -> int:
    """Right-hand-side calls after which a solver counts as stalled: the given number, or the
    model's ``evaluation_rate`` per simulated second (20,000 unless it says: 100,000 per 5 s),
    at least 100,000, so that long runs are not cut short."""
    if max_evaluations is not None:
        return int(max_evaluations)
    rate = getattr(model, "evaluation_rate", 20_000)
    return max(100_000, math.ceil(rate * duration))
