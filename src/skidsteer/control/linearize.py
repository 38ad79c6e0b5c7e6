"""``linearize(vehicle, state, input)``: the Jacobians ``A = ∂f/∂x`` and ``B = ∂f/∂u`` of a
model's ``ẋ = f(x, u)`` at one state and input.

Two routes, by model:

* the MPC's internal models (``unicycle``, ``icr``, ``dynamic``; :mod:`skidsteer.control.mpc`):
  exact, by CasADi's algorithmic differentiation of the same expressions the MPC uses;
  state and input as :func:`skidsteer.control.mpc.build_internal_model`;
* the registered models (``coulomb``, ``slip``, ``thesis-listing``): their own ``rhs``
  (:class:`skidsteer.models.base.Model`; plain Python with switches, iterations and stick, so
  no AD), by central differences with one Richardson extrapolation,
  ``D(h) = (f(x + h e) − f(x − h e))/(2h)``, ``J = (4 D(h/2) − D(h))/3`` (error O(h⁴)),
  with ``h_j = 1e-3 max(1, |x_j|)`` (in the state's own unit). Input ``(cmd_left,
  cmd_right)`` in the units of ``mode`` (rim speeds m/s for ``pid``/``speed``, N·m for
  ``torque``). Where the operating point sits on a switch (stick ↔ slip, the torque
  envelope's corner) the model has no derivative and the result is the average slope across
  it; pick a sliding, unsaturated point.
"""

from __future__ import annotations

import numpy as np

from ..models import get as get_model
from ..physics.contact import MODE_CODES
from ..physics.terrain import FLAT
from ..vehicle import ParameterError
from .mpc import INTERNAL_MODELS, build_internal_model


def linearize(vehicle, state, input, *, model: str = "slip", terrain=None, mode: str = "pid",
              options=None, chi: float = 1.0, x_icr: float = 0.0):
    """``(A, B)`` (numpy arrays, ``n×n`` and ``n×2``) at ``state`` (the model's state order,
    SI) and ``input`` (2 values); see the module docstring."""
    terrain = terrain or FLAT
    x = np.asarray(state, float)
    u = np.asarray(input, float)
    if u.shape != (2,):
        raise ParameterError(f"input: must hold 2 values (left, right), got shape {u.shape}")
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(u))):
        raise ParameterError("state, input: must be finite numbers")
    if model in INTERNAL_MODELS:
        import casadi as ca

        f, nx, names, _ = build_internal_model(model, vehicle, terrain, chi, x_icr)
        if x.shape != (nx,):
            raise ParameterError(f"state: model {model!r} has {nx} states {list(names)}, got "
                                 f"shape {x.shape}")
        xs, us = ca.SX.sym("x", nx), ca.SX.sym("u", 2)
        jac = ca.Function("linearization", [xs, us], [ca.jacobian(f(xs, us), xs),
                                                      ca.jacobian(f(xs, us), us)])
        a, b = jac(x, u)
        return np.array(a), np.array(b)
    m = get_model(model)
    if x.shape != (len(m.state_names),):
        raise ParameterError(f"state: model {model!r} has {len(m.state_names)} states "
                             f"{list(m.state_names)}, got shape {x.shape}")
    if mode not in m.modes:
        raise ParameterError(f"mode = {mode!r}: model {model!r} takes {list(m.modes)}")
    p = m.params(vehicle, terrain, options)
    code = MODE_CODES[mode]

    def f(xv, uv):
        return np.array(m.rhs(list(map(float, xv)), float(uv[0]), float(uv[1]), code, p)[0])

    return _richardson(lambda z: f(z, u), x), _richardson(lambda z: f(x, z), u)


def _richardson(fun, z):
    z = np.asarray(z, float)
    cols = []
    for j in range(len(z)):
        h = 1e-3 * max(1.0, abs(z[j]))
        e = np.zeros_like(z)
        e[j] = 1.0

        def d(step, e=e):
            return (fun(z + step * e) - fun(z - step * e)) / (2 * step)

        cols.append((4 * d(h / 2) - d(h)) / 3)
    return np.column_stack(cols)


def linearize_turn(vehicle, kappa: float, speed: float, *, model: str = "slip", terrain=None,
                   heading: float = 0.0):
    """``(A, B, x, u)``: :func:`linearize` of ``model`` (mode ``speed``: prescribed rim
    speeds, m/s) about the steady turn at curvature ``kappa`` (1/m) and ``speed`` (m/s)
    that :func:`skidsteer.control.limits.steady_turn_state` solves (``kappa = 0``: straight
    driving). About a turn the Coulomb contacts slide, so the Jacobian is the turn's own;
    about straight driving the contacts stick or creep inside the friction band and the
    yaw gain is far too small for a turning step (issue 24: 26× short)."""
    from ..vehicle import ParameterError as _PE
    from .limits import steady_turn_state

    terrain = terrain or FLAT
    x, u, _, ok = steady_turn_state(vehicle, terrain, kappa, speed, heading, model)
    if not ok:
        raise _PE(f"kappa = {kappa!r} 1/m, speed = {speed!r} m/s: no steady turn found")
    a, b = linearize(vehicle, x, u, model=model, terrain=terrain, mode="speed")
    return a, b, x, np.array(u)


def gain_schedule(vehicle, curvatures, speed: float, *, model: str = "slip", terrain=None):
    """A gain-scheduled family: one python-control ``StateSpace`` (states the model's, inputs
    the rim speeds, outputs the states) per curvature of ``curvatures`` (1/m) at ``speed``
    (m/s), as ``{kappa: (sys, x_op, u_op)}``; extra ``skidsteer[control]``."""
    import control as ct

    out = {}
    for k in curvatures:
        a, b, x, u = linearize_turn(vehicle, float(k), speed, model=model, terrain=terrain)
        n = a.shape[0]
        out[float(k)] = (ct.ss(a, b, np.eye(n), np.zeros((n, 2))), x, u)
    return out
