"""The model behind the interfaces other tools call: a python-control
``NonlinearIOSystem`` (:func:`nonlinear_io_system`) and a CasADi ``Function``
(:func:`casadi_function`).

* :func:`nonlinear_io_system` wraps a registered model's own ``rhs``
  (:class:`skidsteer.models.base.Model`): states as the model names them, inputs
  ``cmd_left, cmd_right`` in the units of ``mode`` (rim speeds m/s for the PI loop ``pid``),
  outputs the states; ``control.input_output_response`` then simulates it (python-control,
  Fuller et al., "The Python Control Systems Library", IEEE CDC 2021).
* :func:`casadi_function` is ``f(x, u) -> ẋ`` of an MPC internal model
  (:func:`skidsteer.control.mpc.build_internal_model`): ``dynamic`` is the smooth CasADi
  version of the slip model's equations described there, not the slip model itself (stick,
  load transfer and the PI loop's internals are not in it).
"""

from __future__ import annotations

import numpy as np

from ..models import get as get_model
from ..physics.contact import MODE_CODES
from ..physics.terrain import FLAT
from ..vehicle import ParameterError
from .mpc import build_internal_model


def nonlinear_io_system(vehicle, model: str = "slip", *, terrain=None, mode: str = "pid",
                        options=None, name: str | None = None):
    """``control.NonlinearIOSystem`` of ``model`` (module docstring); extra
    ``skidsteer[control]``."""
    try:
        import control as ct
    except ImportError as e:  # pragma: no cover - optional dependency
        raise ImportError("python-control is needed: pip install 'skidsteer[control]'") from e
    m = get_model(model)
    if mode not in m.modes:
        raise ParameterError(f"mode = {mode!r}: model {model!r} takes {list(m.modes)}")
    p = m.params(vehicle, terrain or FLAT, options)
    code = MODE_CODES[mode]

    def updfcn(t, x, u, params):
        return np.array(m.rhs(list(map(float, x)), float(u[0]), float(u[1]), code, p)[0])

    def outfcn(t, x, u, params):
        return np.asarray(x, float)

    return ct.nlsys(updfcn, outfcn, states=list(m.state_names),
                    inputs=["cmd_left", "cmd_right"], outputs=list(m.state_names),
                    name=name or f"skidsteer_{model.replace('-', '_')}")


def casadi_function(vehicle, internal_model: str = "dynamic", *, terrain=None,
                    chi: float = 1.0, x_icr: float = 0.0):
    """CasADi ``Function`` ``f(x, u) -> ẋ`` (module docstring); extra ``skidsteer[control]``."""
    return build_internal_model(internal_model, vehicle, terrain or FLAT, chi, x_icr)[0]
