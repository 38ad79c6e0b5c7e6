"""MuJoCo backend: a multibody cross-check of the planar model, as the thesis used ADAMS (4.2).

:func:`simulate_mujoco` builds the robot from the :class:`~skidsteer.vehicle.Vehicle` with
:func:`skidsteer.views.export.to_mjcf` (chassis on a free joint, four wheels on hinges, mass split and
inertia handling documented there), drives it with the same laws as the analytic model, and
returns the same :class:`~skidsteer.trajectory.Trajectory`, ``model="mujoco"``.

Frames and states (REP-103, SI). MuJoCo's world is the package's world W (z against gravity);
the ground plane is tilted by ``R_WP`` (:meth:`Plane.rotation`) rather than gravity rotated, so
the reported world pose needs no conversion. The states are defined as the analytic model's
(:mod:`skidsteer.models.coulomb`): ``x, y`` the CG in plane axes, ``(x, y, ·) = R_WPᵀ p_W``; ``yaw`` the
heading of body x projected on the plane, ``atan2(e_y·R_WPᵀ R_WB e_x, e_x·R_WPᵀ R_WB e_x)``,
unwrapped; ``vx, vy`` the CG velocity ``R_WPᵀ v_W`` resolved along and across that heading; ``wz``
the angular velocity about the plane normal. The chassis may pitch and roll a little on its
soft contacts; the pose reports that attitude, the states ignore it.

Drive laws (``drive``), applied before every step from the scenario's schedule. A side's
two wheels are chained by a joint equality (``q_rear = q_front``, the Pioneer's chain drive),
so the side speed is ``ω = (ω_front + ω_rear)/2`` and a side torque is split equally:

* ``drive="motor"``: the ``slip`` model's drive (:mod:`skidsteer.models.slip`), from the same pure
  functions: torque commands through the DC motor model :func:`skidsteer.physics.drive.
  motor_side_torque` at the side speed ``ω``; :class:`~skidsteer.physics.drive.SpeedCommand` through
  the PI loop :func:`skidsteer.physics.drive.pi_speed_torque` (its integral state advanced by explicit
  Euler over each step). Needs the vehicle's ``[motor]`` table.
* ``drive="envelope"``: the ``coulomb`` model's drive: each side's torque command clipped by
  :func:`skidsteer.physics.drive.envelope_clip` at the side's rim speed ``v = ω r``. PI speed commands
  are refused (the envelope model has no motor to close the loop through).

With either drive, :class:`~skidsteer.physics.drive.Hold` locks every wheel by a joint equality, and
:class:`~skidsteer.physics.drive.PrescribedSpeed` is what that type defines, an ideal speed source:
each wheel's lock target is advanced every step by ``(v_side / r) dt``, so the wheel follows
the prescribed angle through a stiff constraint (no servo tracking error, no torque limit);
the torque reported is the lock's constraint torque, the torque the wheels need.

Rotating inertia: each hinge carries :func:`skidsteer.views.export.wheel_armature`, so that a side
rotates with the vehicle's ``motor.side_inertia`` (wheels, gears and rotors), as in ``slip``.

Rolling resistance is an explicit wheel torque ``−fr Nᵢ r s(ω r)`` (thesis 2.3 and 3.1.2:
``Rx = fr Z sign(vx)``), with ``Nᵢ`` the wheel's contact normal force from the previous step and
``s`` the smoothed sign of :func:`skidsteer.physics.friction.smooth_sign` at the vehicle's
``contact.slip_velocity`` (:data:`SLIP_VELOCITY` without a ``[contact]`` table), as ``slip``.
condim-6 rolling friction is not used: it shares the friction cone with sliding and would not
scale with the wheel's own load the way ``fr`` is defined (NOTES.md).

Contact and solver settings: :class:`skidsteer.views.export.ContactSettings`; docs/mujoco.md,
"Contact setting", gives each value and why, and the sensitivity band of the results to them
(:func:`skidsteer.workflows.compare.sensitivity_band`).

MuJoCo's warnings (unstable accelerations, non-finite or huge positions, velocities or
controls, after which MuJoCo silently resets the state or zeroes the control) are caught by a
handler installed for the run, so nothing is printed and no ``MUJOCO_LOG.TXT`` is written, and
raised as :class:`~skidsteer.simulate.SimulationError` with MuJoCo's message.
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import time
from dataclasses import dataclass

import numpy as np

from ..physics.drive import envelope_clip, motor_side_torque, pi_speed_torque
from ..physics.frames import rot_z, rpy_from_matrix
from ..physics.friction import smooth_sign
from ..physics.terrain import FLAT, Heightmap, Plane
from ..physics.terrain.kernel import friction_factor
from ..scenarios import InitialState, Scenario, positive_seconds, prepare_run
from ..trajectory import Trajectory
from ..vehicle import STANDARD_GRAVITY, ParameterError, Vehicle
from ..views.export import WHEEL_NAMES, ContactSettings, mass_layout, to_mjcf, wheel_armature
from . import SimulationError
from .common import liftoff_intervals

STATE_NAMES = ("x", "y", "yaw", "vx", "vy", "wz")
STATE_UNITS = ("m", "m", "rad", "m/s", "m/s", "rad/s")
OUTPUT_NAMES = ("N1", "N2", "N3", "N4", "tau_left", "tau_right", "current_left",
                "current_right", "w1", "w2", "w3", "w4", "kinetic_energy", "potential_energy",
                "contact_energy", "min_load_ratio")
"""Outputs: contact normal forces N1..N4 (N; mean over the steps since the previous sample, see
:func:`simulate_mujoco`); delivered side drive torques (N·m; 0 with the wheels held, the
wheel locks' torque, what the wheels need, when held or at prescribed speeds); motor currents per motor (A; ``drive="motor"`` with
torque or PI commands only, NaN otherwise: a held wheel or an ideal speed source has no motor
model, as in ``slip``); wheel angular speeds w1..w4 (rad/s, positive rolling forward); MuJoCo's
kinetic energy (J; chassis, wheels and their armature, so rotor spin included) and
gravitational potential energy (J, zero at world z = 0); ``contact_energy`` (J), the elastic
energy stored in the soft contacts, ``Σ ½ Nᵢ δᵢ`` with ``δᵢ`` the penetration (a linear
spring's; MuJoCo's contacts are soft, about 0.3 mm deep at rest, and give this energy back
when a wheel unloads, which ``kinetic + potential`` alone does not count); ``min_load_ratio`` (smallest N /
weight's normal component; 0 while a wheel is off the ground)."""

DRIVES = ("motor", "envelope")
"""``drive`` values: the ``slip`` model's DC motor and PI loop, the ``coulomb`` model's
torque envelope (module docstring)."""

SLIP_VELOCITY = 0.01
"""m/s: smoothing band of the rolling-resistance sign for a vehicle without ``[contact]``
(the analytic models' default)."""

MAX_SPEED = 100.0
"""m/s or rad/s: a CG or wheel speed beyond this counts as divergence."""

SETTLE_TIME = 0.2
"""s: the robot is first lowered onto its contacts for this long, held in the plane (see
:func:`_settle`); it is not part of the returned run, which starts at t = 0."""

_SIDES = ((0, 2), (1, 3))  # (front, rear) wheel indices of the left and right side



DRIVE_FOR_MODEL = {"coulomb": "envelope", "slip": "motor", "body3d": "motor"}
"""The MuJoCo drive law (:func:`simulate_mujoco`) that matches each analytic model: the torque
envelope for ``coulomb``, the DC motor and PI loop for ``slip`` and ``body3d`` (which drives as
``slip`` does); any other model names its own in a module attribute ``mujoco_drive``
(:func:`drive_for`)."""


def drive_for(model: str) -> str:
    """The MuJoCo drive law matching analytic model ``model``: :data:`DRIVE_FOR_MODEL`, else
    the model module's ``mujoco_drive``; a ParameterError for a model that has none."""
    from ..models import MODELS

    drive = DRIVE_FOR_MODEL.get(model) or getattr(MODELS.get(model), "mujoco_drive", None)
    if drive not in DRIVES:
        raise ParameterError(f"model = {model!r}: MuJoCo has no drive law matching it; "
                             f"models with one: {comparable_models()}")
    return drive


def comparable_models() -> list[str]:
    """The analytic models :func:`drive_for` knows a MuJoCo drive law for."""
    from ..models import MODELS

    return sorted(n for n in MODELS if n in DRIVE_FOR_MODEL
                  or getattr(MODELS[n], "mujoco_drive", None) in DRIVES)

def _import_mujoco():
    try:
        import mujoco
    except ImportError as e:
        raise ImportError("the MuJoCo backend needs the mujoco package: "
                          "pip install 'skidsteer[mujoco]'") from e
    return mujoco


@contextlib.contextmanager
def _captured_warnings(mujoco):
    """Route MuJoCo's warnings into a list for the duration of a run.

    MuJoCo's default handler prints each warning over several lines and appends it to
    ``MUJOCO_LOG.TXT`` in the working directory; a user handler replaces both
    (``mju_user_warning``, MuJoCo's "Programming / Errors and memory" guide). The previous
    handler is restored afterwards.
    """
    messages: list[str] = []
    previous = mujoco.get_mju_user_warning()
    mujoco.set_mju_user_warning(messages.append)
    try:
        yield messages
    finally:
        mujoco.set_mju_user_warning(previous)


_FATAL_WARNINGS = ("mjWARN_BADQPOS", "mjWARN_BADQVEL", "mjWARN_BADQACC", "mjWARN_BADCTRL")


def _check_warnings(mujoco, data, messages: list[str]) -> None:
    """Raise SimulationError if MuJoCo flagged a non-finite or huge value (it would then reset
    the state or zero the control and carry on)."""
    for name in _FATAL_WARNINGS:
        if data.warning[int(getattr(mujoco.mjtWarning, name))].number > 0:
            text = next((m for m in messages if "unstable" in m or "huge" in m), name)
            raise SimulationError(f"MuJoCo: {text.strip()}")


def _quat(r: np.ndarray, mujoco) -> np.ndarray:
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, np.ascontiguousarray(r).ravel())
    return q


def _settle(mujoco, model, data, start: np.ndarray, normal: np.ndarray, wdof: np.ndarray,
            steps: int) -> None:
    """Let the robot sink onto its soft contacts while held in the plane.

    Placed with the wheels just touching, the contacts carry no force at first, and a robot on
    a slope would slide freely until they build up (about a contact time constant), which
    would decide whether it then holds near the friction angle. Here, after every step, the
    in-plane position is restored, the in-plane and yaw velocities are removed and the wheels
    stopped; motion along the normal and rocking are free, so the robot ends at rest on its
    static loads. The clock is then reset to 0.
    """
    for _ in range(steps):
        mujoco.mj_step(model, data)
        pos = data.qpos[0:3]
        pos[:] = start + ((pos - start) @ normal) * normal
        v = data.qvel[0:3]
        v[:] = (v @ normal) * normal
        n_body = data.xmat[model.body("chassis").id].reshape(3, 3).T @ normal
        w = data.qvel[3:6]
        w[:] = w - (w @ n_body) * n_body
        data.qvel[wdof] = 0.0
    data.qvel[:] = 0.0
    data.time = 0.0
    mujoco.mj_forward(model, data)


def _check_drive(drive: str, mode: str | None, vehicle: Vehicle, inputs) -> None:
    if drive not in DRIVES:
        raise ParameterError(f"drive = {drive!r}: must be one of {list(DRIVES)}")
    if mode not in ("torque", "speed", "pid", "hold"):
        raise ParameterError(f"inputs = {inputs!r}: not a drive schedule (mode must be "
                             "'torque', 'speed', 'pid' or 'hold')")
    if drive == "motor" and mode in ("torque", "pid") and vehicle.motor is None:
        raise ParameterError(f"vehicle {vehicle.name!r}: has no [motor] table, which "
                             "drive = 'motor' needs (or use drive = 'envelope')")
    if drive == "envelope" and mode == "pid":
        raise ParameterError(f"inputs: {inputs.describe()!r} (PI speed control) needs "
                             "drive = 'motor': the torque envelope has no motor model")


def simulate_mujoco(vehicle: Vehicle | None = None, scenario: Scenario | str | None = None, *,
                    inputs=None, terrain: Plane | None = None, duration: float | None = None,
                    initial: InitialState | None = None, output_dt: float = 0.01,
                    drive: str = "motor", contact: ContactSettings | None = None,
                    extent=None) -> Trajectory:
    """Simulate the vehicle as a MuJoCo multibody model over a scenario.

    Parameters
    ----------
    vehicle : Vehicle, default the Pioneer 3-AT preset.
    scenario : Scenario or its registered name; its inputs, terrain, duration, initial state
        and drive overrides are used unless given explicitly below (as
        :func:`skidsteer.simulate.simulate`).
    inputs : a schedule of :mod:`skidsteer.physics.drive` (torque N·m, rim speed m/s, PI-tracked rim
        speed m/s, or hold).
    terrain : :class:`~skidsteer.physics.terrain.Plane`, default flat.
    duration : s. initial : :class:`~skidsteer.scenarios.InitialState` (plane frame).
    output_dt : spacing of the returned samples, s; a whole number of time steps. The wheel
        loads reported at a sample are the mean over the steps since the previous one: a rigid
        chassis on four stiff contacts is hyperstatic and rocks on them by micrometres while
        it skids, so a single step's loads jump between diagonal pairs although their
        short-time mean is steady.
    drive : ``"motor"`` (the ``slip`` model's DC motor and PI loop; for ``model="slip"``) or
        ``"envelope"`` (the ``coulomb`` model's torque envelope; for ``model="coulomb"``).
    contact : contact and solver settings, default :class:`~skidsteer.views.export.ContactSettings`.
    extent : (x_min, x_max, y_min, y_max), m: the height field of a terrain other than a plane
        (:func:`skidsteer.views.export.hfield_of`); default a heightmap's map, else the square the
        run can reach, ``duration × no_load_speed + 1 m`` around the start. A run that leaves
        it is a SimulationError naming the time and the position.

    Returns
    -------
    Trajectory
        ``model="mujoco"``, states :data:`STATE_NAMES`, outputs :data:`OUTPUT_NAMES`;
        ``settings["drive"]`` names the drive law that ran, ``settings["contact"]`` the
        contact settings, ``settings["armature"]`` the hinge armature, kg·m².

    Raises
    ------
    ParameterError
        Bad input. SimulationError: a non-finite or runaway state, or one of MuJoCo's
        instability warnings (after which it would silently reset the state).
    ImportError
        mujoco is not installed.
    """
    mujoco = _import_mujoco()
    run = prepare_run(vehicle, scenario, inputs, terrain, duration, initial)
    vehicle, sc, inputs, terrain = run.vehicle, run.scenario, run.inputs, run.terrain
    duration, initial = run.duration, run.initial
    mode = getattr(inputs, "mode", None)
    _check_drive(drive, mode, vehicle, inputs)
    s = contact or ContactSettings()
    if not isinstance(s, ContactSettings):
        raise ParameterError(f"contact = {s!r}: must be a skidsteer.views.export.ContactSettings")
    dt = s.timestep
    positive_seconds(output_dt, "output_dt")
    every = round(output_dt / dt)
    if every < 1 or abs(every * dt - output_dt) > 1e-9 * output_dt:
        raise ParameterError(f"output_dt = {output_dt!r} s: must be a whole multiple of the "
                             f"time step {dt:g} s")

    if extent is None and not isinstance(terrain, (Plane, Heightmap)):
        reach = duration * vehicle.drive.no_load_speed + 1.0
        extent = (initial.x - reach, initial.x + reach, initial.y - reach, initial.y + reach)
    with _captured_warnings(mujoco) as messages:
        stepper = _Stepper(mujoco, messages, vehicle, terrain, mode, drive, s, initial, every,
                           extent)
        stepper.advance(inputs, max(1, round(duration / dt)))
        traj = stepper.trajectory()
    layout = mass_layout(vehicle)
    traj.settings.update({
        "method": f"mujoco {mujoco.__version__} {s.integrator}", "rtol": math.nan,
        "atol": math.nan, "dt": dt, "output_dt": output_dt, "evaluations": round(duration / dt),
        "drive": {"motor": "DC motor + PI (slip)", "envelope": "torque envelope (coulomb)"}[
            drive], "contact": dataclasses.asdict(s), "wheel_mass": layout.wheel_mass,
        "armature": wheel_armature(vehicle), "inertia_adjusted": layout.adjusted,
        "vehicle_inertia": np.diag(layout.vehicle_inertia).tolist(),
        "gravity": STANDARD_GRAVITY, "inputs": inputs.describe()})
    return dataclasses.replace(traj, scenario=sc.name if sc else None)


class _Stepper:
    """One MuJoCo run kept alive: built and settled at construction, then stepped on by
    :meth:`advance` under any schedule, as often as asked (one ``MjData`` for the whole run, so
    a closed loop can step it hold by hold; :func:`simulate_mujoco` advances it once over the
    whole run). Samples every ``every`` steps and at the end of each advance; states and
    outputs as :func:`simulate_mujoco` documents. Call inside :func:`_captured_warnings`
    (``messages`` is its list)."""

    def __init__(self, mujoco, messages, vehicle, terrain, mode, drive, s, initial, every,
                 extent=None):
        xml_mode = "torque" if mode == "pid" else mode
        self.mujoco, self.messages = mujoco, messages
        patches = terrain.friction_map is not None
        self.model = model = mujoco.MjModel.from_xml_string(
            to_mjcf(vehicle, terrain, mode=xml_mode, settings=s, extent=extent,
                    wheel_grounds=patches))
        self.data = data = mujoco.MjData(model)
        self.vehicle, self.terrain, self.mode, self.drive = vehicle, terrain, mode, drive
        self.dt = dt = s.timestep
        self.every = every
        g = vehicle.geometry
        self.r, self.fr = g.wheel_radius, vehicle.tyre.rolling_resistance
        self.eps = vehicle.contact.slip_velocity if vehicle.contact is not None else SLIP_VELOCITY
        joint = [model.joint(n) for n in WHEEL_NAMES]
        self.wdof = wdof = np.array([j.dofadr[0] for j in joint])
        self.wheel_geom = {model.geom(f"{n}_contact").id: i for i, n in enumerate(WHEEL_NAMES)}
        # a friction map: each wheel's own ground copy takes the map's µ under the wheel
        self.patch = ((terrain.grid(vehicle.tyre.friction_coefficient),
                       [model.geom(f"ground{i + 1}").id for i in range(4)],
                       [model.body(n).id for n in WHEEL_NAMES]) if patches else None)
        self.chassis = model.body("chassis").id
        plane = isinstance(terrain, Plane)
        self.r_wp = r_wp = terrain.rotation() if plane else np.eye(3)
        normal = r_wp[:, 2]

        # initial state: plane pose, settled onto its contacts, then the body velocities on
        # the free joint and wheels rolling without slip; off a plane, the states are world
        # x, y and yaw (R_WP = 1) and the robot starts level above the ground under its CG
        r_wb = r_wp @ rot_z(initial.heading)
        start = r_wp @ np.array([initial.x, initial.y, g.cg_height])
        if not plane:
            start[2] += self._ground_under(vehicle, terrain, initial)
        data.qpos[0:3] = start
        data.qpos[3:7] = _quat(r_wb, mujoco)
        if self.patch is not None:
            mujoco.mj_kinematics(model, data)
            self._patch_friction()
        _settle(mujoco, model, data, start, normal, wdof, round(SETTLE_TIME / dt))
        data.qvel[0:3] = r_wb @ np.array([initial.vx, initial.vy, 0.0])
        data.qvel[3:6] = (0.0, 0.0, initial.yaw_rate)  # free joint: angular velocity, body axes
        if mode != "hold":
            for i, (_, y) in enumerate(vehicle.wheel_positions()):
                data.qvel[wdof[i]] = (initial.vx - initial.yaw_rate * y) / self.r
        mujoco.mj_forward(model, data)
        _check_warnings(mujoco, data, messages)

        self.weight_n = vehicle.weight * (math.cos(terrain.slope) if plane else 1.0)
        self.bounds = None if plane else (extent if extent is not None else terrain.extent)
        self._force6 = np.zeros(6)
        self.rec_t, self.rec_cmd, self.rec_pos, self.rec_mat = [], [], [], []
        self.rec_vel, self.rec_out, self.rec_heading = [], [], []
        self.integral = [0.0, 0.0]  # PI controllers' rim-speed error integrals, m
        self.side_tau = [0.0, 0.0]
        self.currents = [math.nan, math.nan]
        self.locks = [model.equality(f"lock{i + 1}").id for i in range(4)] if mode in (
            "hold", "speed") else []
        self.lock_angle = data.qpos[[j.qposadr[0] for j in joint]].copy()
        if self.locks:
            model.eq_data[self.locks, 0] = self.lock_angle
        self.loads = self._contact_loads()
        self.window, self.window_steps = np.zeros(4), 0
        self.step = 0
        self.started = False

    def _patch_friction(self) -> None:
        """Each wheel's ground copy gets the friction map's µ at the point under the wheel's
        centre (the kernel's rule: the cell's µ, the vehicle's off the map)."""
        grid, grounds, bodies = self.patch
        mu0 = self.vehicle.tyre.friction_coefficient
        for geom, body in zip(grounds, bodies):
            x, y = self.data.xpos[body, 0], self.data.xpos[body, 1]
            self.model.geom_friction[geom, 0] = mu0 * friction_factor(x, y, grid)

    @staticmethod
    def _ground_under(vehicle, terrain, initial) -> float:
        """Highest ground under the four wheel centres at the start (m): the robot is placed
        that far up so that no wheel starts inside the ground; it then settles."""
        c, sn = math.cos(initial.heading), math.sin(initial.heading)
        pts = np.array(vehicle.wheel_positions())
        x = initial.x + c * pts[:, 0] - sn * pts[:, 1]
        y = initial.y + sn * pts[:, 0] + c * pts[:, 1]
        return float(np.max(terrain.height(x, y)))

    def _contact_loads(self, elastic: bool = False):
        mujoco, model, data = self.mujoco, self.model, self.data
        n, energy = np.zeros(4), 0.0
        for k in range(data.ncon):
            c = data.contact[k]
            i = self.wheel_geom.get(c.geom1, self.wheel_geom.get(c.geom2))
            if i is not None:
                mujoco.mj_contactForce(model, data, k, self._force6)
                n[i] += self._force6[0]
                energy += 0.5 * self._force6[0] * max(-c.dist, 0.0)
        return (n, energy) if elastic else n

    def _lock_torques(self) -> np.ndarray:
        """Each lock's constraint torque on its wheel (N·m): the lock rows' forces, ``J = 1``."""
        data, locks = self.data, self.locks
        tau = np.zeros(4)
        eq_rows = data.efc_type[:data.nefc] == int(self.mujoco.mjtConstraint.mjCNSTR_EQUALITY)
        for row in np.flatnonzero(eq_rows):
            k = locks.index(data.efc_id[row]) if data.efc_id[row] in locks else None
            if k is not None:
                tau[k] += data.efc_force[row]
        return tau

    def _sample(self, step: int, cmd, n: np.ndarray) -> tuple:
        """One sample of the current data: ``(t, cmd, position, rotation, 6-velocity, heading,
        outputs)`` (the heading unwrapped next to the last recorded one)."""
        mujoco, model, data = self.mujoco, self.model, self.data
        vel6 = np.zeros(6)
        mujoco.mj_objectVelocity(model, data, mujoco.mjtObj.mjOBJ_BODY, self.chassis, vel6, 0)
        w = data.qvel[self.wdof]
        if self.locks:
            tau = self._lock_torques()
            tl, tr = tau[0] + tau[2], tau[1] + tau[3]
        else:
            tl, tr = self.side_tau
        mat = data.xmat[self.chassis].reshape(3, 3).copy()
        bx = self.r_wp.T @ mat[:, 0]  # body x in plane axes
        h = math.atan2(bx[1], bx[0])
        if self.rec_heading:
            prev = self.rec_heading[-1]
            h = prev + math.remainder(h - prev, 2 * math.pi)
        elastic = self._contact_loads(elastic=True)[1]
        out = (*n, tl, tr, *self.currents, *w, data.energy[1], data.energy[0], elastic,
               n.min() / self.weight_n)
        return step * self.dt, cmd, data.xpos[self.chassis].copy(), mat, vel6, h, out

    def _record(self, step: int, cmd, n: np.ndarray) -> None:
        t, cmd, pos, mat, vel6, h, out = self._sample(step, cmd, n)
        self.rec_t.append(t)
        self.rec_cmd.append(cmd)
        self.rec_pos.append(pos)
        self.rec_mat.append(mat)
        self.rec_vel.append(vel6)
        self.rec_heading.append(h)
        self.rec_out.append(out)

    def current(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(states, pose, outputs)`` of the data now, without recording it (the states as
        :meth:`states`, the pose as :meth:`pose`)."""
        _, _, pos, mat, vel6, h, out = self._sample(self.step, (0.0, 0.0), self.loads)
        v_plane = self.r_wp.T @ vel6[3:6]
        c, sn = math.cos(h), math.sin(h)
        p_plane = self.r_wp.T @ pos
        states = np.array([p_plane[0], p_plane[1], h, c * v_plane[0] + sn * v_plane[1],
                           -sn * v_plane[0] + c * v_plane[1], vel6[0:3] @ self.r_wp[:, 2]])
        return states, np.concatenate([pos, rpy_from_matrix(mat[None])[0]]), np.array(out)

    def _check(self, step: int) -> None:
        data = self.data
        _check_warnings(self.mujoco, data, self.messages)
        t = step * self.dt
        if not (np.all(np.isfinite(data.qpos)) and np.all(np.isfinite(data.qvel))):
            raise SimulationError(f"non-finite MuJoCo state at t = {t:.6g} s")
        if np.max(np.abs(data.qvel)) > MAX_SPEED:
            raise SimulationError(f"diverged: a speed exceeds {MAX_SPEED:g} at t = {t:.6g} s")
        if self.bounds is not None:
            x, y = data.qpos[0], data.qpos[1]
            x0, x1, y0, y1 = self.bounds
            if not (x0 <= x <= x1 and y0 <= y <= y1):
                raise SimulationError(f"left the terrain map at t = {t:.6g} s: CG at (x, y) = "
                                      f"({x:.4g}, {y:.4g}) m, map x in [{x0:g}, {x1:g}], y in "
                                      f"[{y0:g}, {y1:g}] m")

    def advance(self, inputs, to_step: int) -> int:
        """Step from the current step to ``to_step`` under ``inputs`` (a schedule, called at
        each step's time ``step · dt``), sampling every ``every`` steps and at ``to_step``;
        the drive law is applied before every step as :func:`simulate_mujoco` says. Returns
        the index of the first sample this call recorded or re-used (the one at the current
        step: recorded by the previous call, whose last sample it was)."""
        mujoco, model, data = self.mujoco, self.model, self.data
        dt, r, wdof, mode = self.dt, self.r, self.wdof, self.mode
        motor, drive = self.vehicle.motor, self.drive
        tau_max = self.vehicle.drive.max_side_torque
        v0 = self.vehicle.drive.no_load_speed
        first = max(len(self.rec_t) - 1, 0)
        for step in range(self.step, to_step + 1):
            cmd = tuple(float(c) for c in inputs(step * dt))
            w = data.qvel[wdof]
            rates = (0.0, 0.0)
            if mode in ("torque", "pid"):
                for side, (front, rear) in enumerate(_SIDES):
                    omega = (w[front] + w[rear]) / 2
                    if drive == "envelope":
                        tau = envelope_clip(cmd[side], omega * r, tau_max, v0)
                    elif mode == "torque":
                        tau, self.currents[side] = motor_side_torque(cmd[side], omega, motor)
                    else:
                        tau, self.currents[side], rate = pi_speed_torque(
                            cmd[side], self.integral[side], omega, r, motor)
                        rates = (rate, rates[1]) if side == 0 else (rates[0], rate)
                    self.side_tau[side] = tau
                    data.ctrl[front] = data.ctrl[rear] = tau / 2
            elif mode == "speed":
                model.eq_data[self.locks, 0] = self.lock_angle
            if mode != "hold":
                data.qfrc_applied[wdof] = [
                    -self.fr * self.loads[i] * r * smooth_sign(w[i] * r, self.eps)
                    for i in range(4)]
            sample = step == to_step or step % self.every == 0
            if sample and (step > self.step or not self.started):
                mujoco.mj_forward(model, data)  # actuator forces and energy for these controls
                self._check(step)
                ws = self.window_steps
                self._record(step, cmd, self.window / ws if ws else self.loads)
                self.window, self.window_steps = np.zeros(4), 0
                self.started = True
            if step == to_step:
                break
            if mode == "speed":  # the lock targets of the next step (after any sample here)
                for side, wheels in enumerate(_SIDES):
                    self.lock_angle[list(wheels)] += cmd[side] / r * dt
            if self.patch is not None:
                self._patch_friction()
            mujoco.mj_step(model, data)
            _check_warnings(mujoco, data, self.messages)
            self.integral[0] += rates[0] * dt
            self.integral[1] += rates[1] * dt
            self.loads = self._contact_loads()
            self.window += self.loads
            self.window_steps += 1
        self.step = to_step
        return first

    def states(self, first: int = 0) -> np.ndarray:
        """(n, 6) :data:`STATE_NAMES` of the samples from index ``first`` on."""
        vel = np.array(self.rec_vel[first:])
        p_plane = np.array(self.rec_pos[first:]) @ self.r_wp
        heading = np.array(self.rec_heading[first:])
        normal = self.r_wp[:, 2]
        v_plane = vel[:, 3:6] @ self.r_wp
        c, sn = np.cos(heading), np.sin(heading)
        velocity = np.column_stack([c * v_plane[:, 0] + sn * v_plane[:, 1],
                                    -sn * v_plane[:, 0] + c * v_plane[:, 1],
                                    vel[:, 0:3] @ normal])
        return np.column_stack([p_plane[:, :2], heading, velocity])

    def pose(self, first: int = 0) -> np.ndarray:
        """(n, 6) world pose X, Y, Z (m), roll, pitch, yaw (rad) of the samples."""
        return np.column_stack([np.array(self.rec_pos[first:]),
                                rpy_from_matrix(np.array(self.rec_mat[first:]))])

    def outputs(self, first: int = 0) -> np.ndarray:
        """(n, len(OUTPUT_NAMES)) of the samples."""
        return np.array(self.rec_out[first:])

    def trajectory(self) -> Trajectory:
        """Every sample so far as a :class:`~skidsteer.trajectory.Trajectory`."""
        t = np.array(self.rec_t)
        states = self.states()
        if not np.all(np.isfinite(states)):
            raise SimulationError("non-finite state in the MuJoCo solution")
        out = self.outputs()
        outputs = {n: out[:, i] for i, n in enumerate(OUTPUT_NAMES)}
        heading, velocity = states[:, 2], states[:, 3:6]
        return Trajectory(
            t=t, states=states, state_names=STATE_NAMES, state_units=STATE_UNITS,
            inputs=np.array(self.rec_cmd), outputs=outputs, pose=self.pose(),
            plane_xy=states[:, :2], heading=heading, velocity=velocity, vehicle=self.vehicle,
            terrain=self.terrain, model="mujoco", scenario=None,
            events=liftoff_intervals(t, outputs), settings={}, input_mode=self.mode)


@dataclass(frozen=True)
class RolloutBaseline:
    """Result of :func:`rollout_baseline`.

    Attributes
    ----------
    states : np.ndarray
        (nbatch, nstate) final MuJoCo full-physics states (``mjSTATE_FULLPHYSICS``: time,
        qpos, qvel, act, ...; MuJoCo's own units: s, m, quaternion, m/s, rad/s).
    wall_time : float
        Wall-clock seconds of the :func:`mujoco.rollout.rollout` call alone.
    n_steps : int
    timestep : float
        MuJoCo's default step, s (0.002).
    model : object
        The ``mujoco.MjModel`` that ran (default settings).
    """

    states: np.ndarray
    wall_time: float
    n_steps: int
    timestep: float
    model: object


def rollout_baseline(vehicle: Vehicle | None = None, terrain: Plane = FLAT, *,
                     side_torques: tuple[float, float] = (2.0, 2.0), n_steps: int = 5000,
                     nbatch: int = 1) -> RolloutBaseline:
    """The same generated robot at MuJoCo's **default** settings, stepped in C: a baseline.

    The model is :func:`skidsteer.views.export.to_mjcf` with ``mujoco_defaults=True``: geometry,
    masses, tyre joints, armature and friction µ from the vehicle, everything else MuJoCo's default (Euler
    integrator, 2 ms step, pyramidal cone, Newton solver, default ``solref``/``solimp``, no
    noslip), wheels driven by plain motors with constant controls: ``side_torques`` (N·m, left,
    right) split equally over a side's two wheels, for ``n_steps`` steps by
    :func:`mujoco.rollout.rollout` (no Python in the loop: no envelope, motor model, PI loop or
    rolling resistance). It starts from the robot standing at the plane origin with the wheels
    just touching (no settling), ``nbatch`` identical copies. What it measures is MuJoCo's raw
    stepping cost of this model, the floor under :func:`simulate_mujoco`'s per-step Python
    drive laws; its trajectories are not the cross-check's (other settings, no drive laws).

    Parameters
    ----------
    vehicle : Vehicle, default the Pioneer 3-AT preset. terrain : Plane.
    side_torques : (left, right) side torques, N·m. n_steps : int, ≥ 1. nbatch : int, ≥ 1.

    Returns
    -------
    RolloutBaseline
    """
    mujoco = _import_mujoco()
    from mujoco import rollout

    from ..vehicle import pioneer3at

    vehicle = vehicle or pioneer3at()
    for name, v in (("n_steps", n_steps), ("nbatch", nbatch)):
        if isinstance(v, bool) or not isinstance(v, int) or v < 1:
            raise ParameterError(f"{name} = {v!r}: must be a positive whole number")
    if len(side_torques) != 2 or not all(math.isfinite(float(x)) for x in side_torques):
        raise ParameterError(f"side_torques = {side_torques!r}: must be two finite N*m values")
    with _captured_warnings(mujoco) as messages:
        model = mujoco.MjModel.from_xml_string(
            to_mjcf(vehicle, terrain, mode="torque", mujoco_defaults=True))
        data = mujoco.MjData(model)
        spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
        state0 = np.zeros(mujoco.mj_stateSize(model, spec))
        mujoco.mj_getState(model, data, state0, spec)
        left, right = (float(x) / 2 for x in side_torques)
        ctrl = np.array([left, right, left, right])  # actuators drive1..4: FL, FR, RL, RR
        control = np.tile(ctrl, (nbatch, n_steps, 1))
        initial = np.tile(state0, (nbatch, 1))
        t0 = time.perf_counter()
        states, _ = rollout.rollout(model, data, initial, control, nstep=n_steps)
        wall = time.perf_counter() - t0
        if messages:
            raise SimulationError(f"MuJoCo: {messages[0].strip()}")
    return RolloutBaseline(states[:, -1, :].copy(), wall, n_steps, float(model.opt.timestep),
                           model)
