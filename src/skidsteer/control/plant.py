"""Plants for closed-loop runs: any registered model on the scipy or compiled backend
(:class:`Plant`), the MuJoCo multibody model (:class:`MujocoPlant`, one ``MjData`` stepped on),
or the perfect-rolling unicycle, advanced one zero-order-hold interval at a time
(:func:`make_plant` picks by backend).

:class:`Plant` carries the model's full state from one controller interval to the next
(wheel spin and PI integrals included), so a closed loop is the same physics as
:func:`skidsteer.simulate.simulate` with a piecewise-constant input that is decided on line.
Input modes are the models' own (:data:`skidsteer.physics.contact.MODE_CODES`): ``"pid"`` (rim speeds,
m/s, tracked by the vehicle's PI loop, :func:`skidsteer.physics.drive.pi_speed_torque`), ``"speed"``
(rim speeds imposed) and ``"torque"`` (side torques, N·m, through the motor model).

The unicycle (:data:`UNICYCLE`) is the kinematic reference plant: no slip, the body moves at
``v = (u_l + u_r)/2`` and turns at ``ω = (u_r − u_l)/t`` for rim speeds ``u`` (m/s) and track
``t`` (m), whatever the input mode of the speed kind (the rolling constraint of a differential
drive; Siciliano et al., *Robotics*, 2009, 11.2).
"""

from __future__ import annotations

import math
from types import SimpleNamespace
from typing import NamedTuple

import numpy as np

from ..backends import SimulationError, compiled_method
from ..backends.common import time_grid
from ..models import get as get_model
from ..models.base import plane_pose
from ..physics.contact import MODE_CODES
from ..physics.terrain import FLAT, Plane
from ..scenarios import InitialState
from ..vehicle import ParameterError, Vehicle, pioneer3at


class UnicycleParams(NamedTuple):
    half_track: float
    """``t/2``, m."""


def _unicycle_rhs(y, cmd_left, cmd_right, mode, p):
    """``(ẏ, outputs)`` of the rolling unicycle: rim speeds in, no slip (module docstring)."""
    v = 0.5 * (cmd_left + cmd_right)
    w = (cmd_right - cmd_left) / (2.0 * p.half_track)
    c, s = math.cos(y[2]), math.sin(y[2])
    return (v * c, v * s, w), (cmd_left, cmd_right)


def _unicycle_geometry(states, terrain, vehicle):
    xy, heading = states[:, :2], states[:, 2]
    pose = plane_pose(terrain, xy, heading, vehicle.geometry.cg_height)
    vel = np.full((len(states), 3), np.nan)  # filled from the commands by the loop
    return xy, heading, pose, vel


UNICYCLE = SimpleNamespace(
    name="unicycle", state_names=("x", "y", "yaw"), state_units=("m", "m", "rad"),
    output_names=("rim_left", "rim_right"), modes=("speed", "pid"), tolerances=(1e-6, 1e-9),
    params=lambda vehicle, terrain, options=None: UnicycleParams(vehicle.geometry.track / 2),
    method_for=lambda mode, vehicle, inputs=None: "RK45", check_mode=lambda vehicle, mode: None,
    initial_state=lambda initial, terrain, vehicle: np.array(
        [initial.x, initial.y, initial.heading]),
    rhs=_unicycle_rhs, liftoff=lambda outputs: 1.0, geometry=_unicycle_geometry)
"""The perfect-rolling plant, with the attributes of :class:`skidsteer.models.base.Model`."""

PLANT_BACKENDS = ("scipy", "compiled", "mujoco")


class Plant:
    """A model of a vehicle on a terrain, advanced interval by interval.

    Parameters
    ----------
    vehicle : default the Pioneer 3-AT preset. terrain : default flat.
    model : a name of :data:`skidsteer.models.MODELS` or ``"unicycle"``.
    backend : ``"scipy"`` (solve_ivp, the model's default method) or ``"compiled"`` (numba,
        Rosenbrock ROS34PW2 or RK45 as :func:`skidsteer.simulate.simulate` picks them).
    options : :class:`skidsteer.models.ModelOptions`.
    rtol, atol : integration tolerances (default the model's, :attr:`Model.tolerances`).
    """

    def __init__(self, vehicle: Vehicle | None = None, terrain: Plane | None = None,
                 model: str = "slip", backend: str = "scipy", options=None,
                 rtol: float | None = None, atol: float | None = None):
        self.vehicle = vehicle or pioneer3at()
        self.terrain = terrain or FLAT
        if backend not in PLANT_BACKENDS or backend == "mujoco":
            raise ParameterError(f"backend = {backend!r}: Plant takes ['scipy', 'compiled']; "
                                 "for 'mujoco' use MujocoPlant (or make_plant)")
        self.model = UNICYCLE if model == "unicycle" else get_model(model)
        self.backend = backend
        self.params = self.model.params(self.vehicle, self.terrain, options)
        self.options = options
        self.rtol = self.model.tolerances[0] if rtol is None else float(rtol)
        self.atol = self.model.tolerances[1] if atol is None else float(atol)

    @property
    def name(self) -> str:
        return self.model.name

    def initial_state(self, initial: InitialState) -> np.ndarray:
        return np.asarray(self.model.initial_state(initial, self.terrain, self.vehicle), float)

    def start(self, initial: InitialState, mode: str) -> np.ndarray:
        """The state to start a closed-loop run from (any state can be restarted here)."""
        return self.initial_state(initial)

    def initial_outputs(self, x, mode: str) -> np.ndarray:
        """The model's outputs at state ``x`` under no command (the first observation's)."""
        return np.asarray(self.model.rhs(list(map(float, x)), 0.0, 0.0, MODE_CODES[mode],
                                         self.params)[1], float)

    def check_mode(self, mode: str) -> None:
        if mode not in self.model.modes:
            raise ParameterError(f"command mode {mode!r}: model {self.name!r} takes "
                                 f"{list(self.model.modes)}")
        self.model.check_mode(self.vehicle, mode)

    def advance(self, x0, cmd, mode: str, t0: float, t1: float, output_dt: float,
                outputs: bool = True):
        """Hold ``cmd = (left, right)`` from ``t0`` to ``t1`` (s) starting at state ``x0``:
        ``(times, states, outputs)`` on the grid ``time_grid(t0, t1, output_dt)`` (``t0``
        included); ``outputs=False`` skips the model's outputs (None), which cost more than
        the compiled integration itself (the Gymnasium environment needs the state only)."""
        grid = time_grid(t0, t1, output_dt)
        code = MODE_CODES[mode]
        cl, cr = float(cmd[0]), float(cmd[1])
        if not (math.isfinite(cl) and math.isfinite(cr)):
            raise SimulationError(f"non-finite command ({cl}, {cr}) at t = {t0:.6g} s")
        m, p = self.model, self.params
        rtol, atol = self.rtol, self.atol
        if self.backend == "compiled" and m is not UNICYCLE:  # pragma: no mutate
            states = self._advance_compiled(x0, cl, cr, code, mode, grid,  # pragma: no mutate
                                            rtol, atol)  # pragma: no mutate
        else:
            from scipy.integrate import solve_ivp  # here: `skidsteer track --help` stays fast

            def f(t, y):
                return m.rhs(y.tolist(), cl, cr, code, p)[0]

            sol = solve_ivp(f, (t0, t1), np.asarray(x0, float),
                            method=m.method_for(mode, self.vehicle), rtol=rtol, atol=atol,
                            t_eval=grid)
            if sol.status != 0:
                raise SimulationError(f"solver failed at t = {sol.t[-1]:.6g} s: {sol.message}")
            states = sol.y.T
        if not np.all(np.isfinite(states)):
            raise SimulationError(f"non-finite state between {t0:.6g} s and {t1:.6g} s")
        if not outputs:
            return grid, states, None
        outs = np.array([m.rhs(list(map(float, s)), cl, cr, code, p)[1] for s in states])
        return grid, states, outs

    def _advance_compiled(self, x0, cl, cr, code, mode, grid, rtol, atol):  # pragma: no mutate block
        from .. import integrate as _integrate
        from ..backends import compiled

        method = compiled_method(self.model.method_for(mode, self.vehicle))
        ctx = (np.zeros(1), np.array([cl]), np.array([cr]), False, code,
               compiled.flat_params(self.params))
        edges = np.array([grid[0], grid[-1]])
        out = np.empty((len(grid), len(x0)))
        stats = np.zeros(_integrate.N_STATS)
        status = compiled.run_kernel(self.model, method, ctx, np.asarray(x0, float), edges,
                                     grid, out, stats, rtol=rtol, atol=atol, cap=200_000)
        if status != _integrate.OK:
            raise SimulationError(f"solver {_integrate.STATUS_NAMES[status]} at t = "
                                  f"{stats[_integrate.T_REACHED]:.6g} s")
        return out

    def wheel_speeds(self, states, outputs, cmd) -> tuple[float, float]:
        """Wheel angular speeds (rad/s) of one sample: the rim speeds the contacts met (output
        ``rim_*``) over r, whatever drives them (the slip model's wheel states, the massless
        wheels' balance, or prescribed rims, which the slip model's wheel states do not
        follow); NaN for a model without rim outputs (every model with wheel states has
        them)."""
        r = self.vehicle.geometry.wheel_radius
        onames = self.model.output_names
        if "rim_left" in onames:
            return (float(outputs[onames.index("rim_left")]) / r,
                    float(outputs[onames.index("rim_right")]) / r)
        return (math.nan, math.nan)

    def body_velocity(self, states: np.ndarray, cmds: np.ndarray) -> np.ndarray:
        """(N, 3) ``vx, vy`` (m/s), ``wz`` (rad/s), body axes; the unicycle's from its
        commanded rim speeds."""
        if self.model is UNICYCLE:
            ht = self.params.half_track
            return np.column_stack([(cmds[:, 0] + cmds[:, 1]) / 2, np.zeros(len(cmds)),
                                    (cmds[:, 1] - cmds[:, 0]) / (2 * ht)])
        return self.model.geometry(np.atleast_2d(states), self.terrain, self.vehicle)[3]


MUJOCO_STATE_NAMES = ("x", "y", "yaw", "vx", "vy", "wz", "omega_left", "omega_right",
                      "X", "Y", "Z", "roll", "pitch", "world_yaw")
"""States of :class:`MujocoPlant`'s samples: the MuJoCo backend's plane states
(:data:`skidsteer.backends.mujoco.STATE_NAMES`; m, rad, m/s, rad/s), each side's wheel speed
(rad/s, the mean of its two chained wheels) and the chassis's world pose (m, rad)."""


def _mujoco_geometry(states, terrain, vehicle):
    states = np.atleast_2d(states)
    return states[:, :2], states[:, 2], states[:, 8:14], states[:, 3:6]


class MujocoPlant:
    """The MuJoCo multibody model (:mod:`skidsteer.backends.mujoco`) as a closed-loop plant.

    MuJoCo's state (contacts' warm start, wheel angles, the drive's PI integrals) cannot be
    rebuilt from a model state, so one ``MjData`` is kept alive for the whole run
    (:meth:`start` builds and settles it) and stepped on hold by hold by :meth:`advance`,
    the command held (zero-order hold); the observation is read from that ``MjData``. The
    drive laws are the backend's: ``model="slip"`` the DC motor and PI loop (modes ``pid``,
    ``speed``, ``torque``), ``model="coulomb"`` the torque envelope (``speed``, ``torque``)
    (:data:`skidsteer.backends.mujoco.DRIVE_FOR_MODEL`). States: :data:`MUJOCO_STATE_NAMES`.

    Parameters
    ----------
    vehicle : default the Pioneer 3-AT preset. terrain : default flat.
    model : the analytic model whose drive laws MuJoCo runs (``slip`` or ``coulomb``).
    contact : :class:`skidsteer.views.export.ContactSettings` (default the backend's).
    """

    backend = "mujoco"
    options = None

    def __init__(self, vehicle: Vehicle | None = None, terrain: Plane | None = None,
                 model: str = "slip", contact=None):
        from ..backends.mujoco import DRIVE_FOR_MODEL, OUTPUT_NAMES, _import_mujoco
        from ..views.export import ContactSettings

        self._mujoco = _import_mujoco()
        self.vehicle = vehicle or pioneer3at()
        self.terrain = terrain or FLAT
        if model not in DRIVE_FOR_MODEL:
            raise ParameterError(f"model = {model!r}: the MuJoCo plant runs the drive laws of "
                                 f"{sorted(DRIVE_FOR_MODEL)}")
        self.name = model
        self.drive = DRIVE_FOR_MODEL[model]
        self.contact = contact or ContactSettings()
        modes = ("pid", "speed", "torque") if self.drive == "motor" else ("speed", "torque")
        self.model = SimpleNamespace(
            name="mujoco", state_names=MUJOCO_STATE_NAMES, output_names=OUTPUT_NAMES,
            modes=modes, geometry=_mujoco_geometry)
        self._stepper = None
        self._last = None

    def check_mode(self, mode: str) -> None:
        if mode not in self.model.modes:
            raise ParameterError(f"command mode {mode!r}: the MuJoCo plant with drive "
                                 f"{self.drive!r} takes {list(self.model.modes)}")
        if self.drive == "motor" and mode in ("pid", "torque") and self.vehicle.motor is None:
            raise ParameterError(f"vehicle {self.vehicle.name!r}: has no [motor] table, which "
                                 f"mode {mode!r} of the MuJoCo plant needs")

    def _row(self, states, pose, outputs):
        from ..backends.mujoco import OUTPUT_NAMES

        w = [outputs[OUTPUT_NAMES.index(f"w{i}")] for i in (1, 2, 3, 4)]
        return np.concatenate([states, [(w[0] + w[2]) / 2, (w[1] + w[3]) / 2], pose])

    def start(self, initial: InitialState, mode: str) -> np.ndarray:
        """Build the MuJoCo model for ``mode``, settle it at ``initial``: its first state."""
        from ..backends.mujoco import _captured_warnings, _Stepper

        self.check_mode(mode)
        with _captured_warnings(self._mujoco) as messages:
            self._stepper = _Stepper(self._mujoco, messages, self.vehicle, self.terrain, mode,
                                     self.drive, self.contact, initial, 1)
            states, pose, out = self._stepper.current()
        self._mode = mode
        self._last = self._row(states, pose, out)
        self._first_outputs = out
        return self._last.copy()

    def initial_outputs(self, x, mode: str) -> np.ndarray:
        return self._first_outputs

    def advance(self, x0, cmd, mode: str, t0: float, t1: float, output_dt: float):
        """Step the live ``MjData`` from ``t0`` to ``t1`` (s) with ``cmd`` held; ``x0`` must
        be the state this plant returned last (it cannot restart from another).
        ``(times, states, outputs)`` on the output grid from ``t0``."""
        from ..backends.mujoco import _captured_warnings

        st = self._stepper
        if st is None or mode != self._mode:
            raise SimulationError(f"MuJoCo plant: advance in mode {mode!r} before start() in it")
        if not np.array_equal(np.asarray(x0, float), self._last):
            raise SimulationError("MuJoCo plant: cannot restart from a given state; advance "
                                  "from the state it returned last")
        cl, cr = float(cmd[0]), float(cmd[1])
        if not (math.isfinite(cl) and math.isfinite(cr)):
            raise SimulationError(f"non-finite command ({cl}, {cr}) at t = {t0:.6g} s")
        dt = st.dt
        every = round(output_dt / dt)
        if every < 1 or abs(every * dt - output_dt) > 1e-9 * output_dt:
            raise ParameterError(f"output_dt = {output_dt!r} s: must be a whole multiple of the "
                                 f"MuJoCo time step {dt:g} s")
        if round(t0 / dt) != st.step:
            raise SimulationError(f"MuJoCo plant: at t = {st.step * dt:.6g} s, asked to "
                                  f"advance from {t0:.6g} s")
        st.every = every
        with _captured_warnings(self._mujoco) as messages:
            st.messages = messages
            first = st.advance(lambda t: (cl, cr), round(t1 / dt))
        states, pose, outs = st.states(first), st.pose(first), st.outputs(first)
        rows = np.array([self._row(s_, p_, o_) for s_, p_, o_ in zip(states, pose, outs)])
        self._last = rows[-1]
        return np.array(st.rec_t[first:]), rows, outs

    def wheel_speeds(self, states, outputs, cmd) -> tuple[float, float]:
        """Each side's wheel speed (rad/s)."""
        return float(states[6]), float(states[7])

    def body_velocity(self, states: np.ndarray, cmds: np.ndarray) -> np.ndarray:
        """(N, 3) ``vx, vy`` (m/s), ``wz`` (rad/s), body axes."""
        return np.atleast_2d(states)[:, 3:6]


def make_plant(vehicle: Vehicle | None = None, terrain: Plane | None = None,
               model: str = "slip", backend: str = "scipy"):
    """:class:`Plant` for ``scipy``/``compiled``, :class:`MujocoPlant` for ``mujoco``."""
    if backend == "mujoco":
        if model == "unicycle":
            raise ParameterError("model = 'unicycle' with backend = 'mujoco': the unicycle is "
                                 "a kinematic plant; MuJoCo runs 'slip' or 'coulomb'")
        return MujocoPlant(vehicle, terrain, model=model)
    return Plant(vehicle, terrain, model=model, backend=backend)
