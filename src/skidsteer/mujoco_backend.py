"""MuJoCo backend: a multibody cross-check of the planar model, as the thesis used ADAMS (4.2).

:func:`simulate_mujoco` builds the robot from the :class:`~skidsteer.vehicle.Vehicle` with
:func:`skidsteer.export.to_mjcf` (chassis on a free joint, four wheels on hinges, mass split and
inertia handling documented there), drives it with the same laws as the analytic model, and
returns the same :class:`~skidsteer.trajectory.Trajectory`, ``model="mujoco"``.

Frames and states (REP-103, SI). MuJoCo's world is the package's world W (z against gravity);
the ground plane is tilted by ``R_WP`` (:meth:`Plane.rotation`) rather than gravity rotated, so
the reported world pose needs no conversion. The states are defined as the analytic model's
(:mod:`skidsteer.model`): ``x, y`` the CG in plane axes, ``(x, y, ·) = R_WPᵀ p_W``; ``yaw`` the
heading of body x projected on the plane, ``atan2(e_y·R_WPᵀ R_WB e_x, e_x·R_WPᵀ R_WB e_x)``,
unwrapped; ``vx, vy`` the CG velocity ``R_WPᵀ v_W`` resolved along and across that heading; ``wz``
the angular velocity about the plane normal. The chassis may pitch and roll a little on its
soft contacts; the pose reports that attitude, the states ignore it.

Drive laws, applied before every step from the scenario's schedule:

* ``"torque"``: each side's command is clipped by :func:`skidsteer.drive.envelope_clip` at the
  side's rim speed ``v = r (ω_front + ω_rear)/2`` and split equally over its two wheels, whose
  joints are chained (``q_rear = q_front``, a joint equality: the Pioneer's chain drive);
* ``"speed"``: a velocity servo per wheel to ``v_side / r`` with gain ``kv``, its torque limited to
  ``max_side_torque / 2`` per wheel (a side's two wheels share the side's limit);
* ``"hold"``: every wheel locked by a joint equality (a constraint, so it does not creep).

Rolling resistance is an explicit wheel torque ``−fr Nᵢ r s(ω r)`` (thesis 2.3 and 3.1.2:
``Rx = fr Z sign(vx)``), with ``Nᵢ`` the wheel's contact normal force from the previous step and
``s`` the smoothed sign of :func:`skidsteer.friction.smooth_sign` at the analytic model's 1 cm/s.
condim-6 rolling friction is not used: it shares the friction cone with sliding and would not
scale with the wheel's own load the way ``fr`` is defined (NOTES.md).

Contact and solver settings (:class:`skidsteer.export.ContactSettings`, from the MuJoCo
modelling guide, "Computation" and "XML reference/option"):

* ``cone="elliptic"``: the friction circle ``|F_t| ≤ µ N`` that the analytic model's
  isotropic sliding uses; MuJoCo's default pyramidal cone approximates it by facets and
  makes friction direction-dependent. ``condim=3``: sliding friction only, no torsional or
  rolling friction, matching the planar model's point contacts. ``µ`` is the vehicle's on
  both the wheels and the ground (MuJoCo takes the larger of the two).
* ``impratio=10``: makes the frictional dimensions ten times stiffer than the normal one
  (only meaningful with elliptic cones), which reduces the soft-contact slip under traction.
* ``noslip_iterations=20``: MuJoCo's soft contacts creep under any tangential load by design
  (the force comes from a velocity-dependent reference). The noslip post-processor re-solves
  the friction forces without regularisation, so a robot held below the friction angle stays
  put (tests: less than 1 mm in 5 s) and a rolling wheel does not slip under traction.
* ``solref=(0.02, 1)``, ``solimp=(0.95, 0.99, 0.001)``: MuJoCo's default critically damped
  20 ms contact time constant with a high impedance, so the static sinkage is about 0.02 mm and
  the effective rolling radius equals ``r`` to 0.02 %, which the straight-run test needs.
  Stiffer contacts (5 ms) made the hyperstatic four-wheel support chatter more while skidding.
* ``integrator="implicitfast"``, ``timestep=1 ms``: the recommended integrator; it treats the
  speed servo's ``kv`` implicitly, so a stiff servo (``kv = 100 N·m·s/rad``, 1 ms time constant
  on the loaded wheel) stays stable at this step.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from .drive import envelope_clip
from .export import WHEEL_NAMES, ContactSettings, mass_layout, to_mjcf
from .frames import rot_z, rpy_from_matrix
from .friction import smooth_sign
from .models import ModelOptions as CoulombOptions
from .scenarios import InitialState, Scenario, positive_seconds, prepare_run
from .backends import SimulationError, liftoff_intervals
from .terrain import Plane
from .trajectory import Trajectory
from .vehicle import STANDARD_GRAVITY, ParameterError, Vehicle

STATE_NAMES = ("x", "y", "yaw", "vx", "vy", "wz")
STATE_UNITS = ("m", "m", "rad", "m/s", "m/s", "rad/s")
OUTPUT_NAMES = ("N1", "N2", "N3", "N4", "tau_left", "tau_right", "w1", "w2", "w3", "w4",
                "min_load_ratio")
"""Outputs: contact normal forces N1..N4 (N; mean over the steps since the previous sample, see
:func:`simulate_mujoco`), delivered side drive torques (N·m; 0 with the
wheels held), wheel angular speeds w1..w4 (rad/s, positive rolling forward) and
``min_load_ratio`` (smallest N / weight's normal component; 0 while a wheel is off the ground)."""

MAX_SPEED = 100.0
"""m/s or rad/s: a CG or wheel speed beyond this counts as divergence."""

SETTLE_TIME = 0.2
"""s: the robot is first lowered onto its contacts for this long, held in the plane (see
:func:`_settle`); it is not part of the returned run, which starts at t = 0."""

_SIDES = ((0, 2), (1, 3))  # (front, rear) wheel indices of the left and right side


def _import_mujoco():
    try:
        import mujoco
    except ImportError as e:
        raise ImportError("the MuJoCo backend needs the mujoco package: "
                          "pip install 'skidsteer[mujoco]'") from e
    return mujoco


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


def simulate_mujoco(vehicle: Vehicle | None = None, scenario: Scenario | str | None = None, *,
                    inputs=None, terrain: Plane | None = None, duration: float | None = None,
                    initial: InitialState | None = None, output_dt: float = 0.01,
                    timestep: float | None = None,
                    settings: ContactSettings | None = None) -> Trajectory:
    """Simulate the vehicle as a MuJoCo multibody model over a scenario.

    Parameters
    ----------
    vehicle : Vehicle, default the Pioneer 3-AT preset.
    scenario : Scenario or its registered name; its inputs, terrain, duration, initial state
        and drive overrides are used unless given explicitly below (as
        :func:`skidsteer.simulate.simulate`).
    inputs : a schedule of :mod:`skidsteer.drive` (torque N·m, rim speed m/s, or hold).
    terrain : :class:`~skidsteer.terrain.Plane`, default flat.
    duration : s. initial : :class:`~skidsteer.scenarios.InitialState` (plane frame).
    output_dt : spacing of the returned samples, s; a whole number of time steps. The wheel
        loads reported at a sample are the mean over the steps since the previous one: a rigid chassis on four stiff contacts is
        hyperstatic and rocks on them by micrometres while it skids, so a single step's loads
        jump between diagonal pairs although their short-time mean is steady.
    timestep : MuJoCo step, s (default ``settings.timestep``, 1 ms).
    settings : contact and solver settings, default :class:`~skidsteer.export.ContactSettings`.

    Returns
    -------
    Trajectory
        ``model="mujoco"``, states :data:`STATE_NAMES`, outputs :data:`OUTPUT_NAMES`.

    Raises
    ------
    ParameterError
        Bad input. SimulationError: a non-finite or runaway state, or MuJoCo's bad-acceleration
        warning (which would otherwise silently reset the state).
    ImportError
        mujoco is not installed.
    """
    mujoco = _import_mujoco()
    run = prepare_run(vehicle, scenario, inputs, terrain, duration, initial)
    vehicle, sc, inputs, terrain = run.vehicle, run.scenario, run.inputs, run.terrain
    duration, initial = run.duration, run.initial
    mode = getattr(inputs, "mode", None)
    if mode not in ("torque", "speed", "hold"):
        raise ParameterError(f"inputs = {inputs!r}: not a drive schedule (mode must be "
                             "'torque', 'speed' or 'hold')")
    s = settings or ContactSettings()
    if timestep is not None:
        s = dataclasses.replace(s, timestep=timestep)
    dt = s.timestep
    positive_seconds(output_dt, "output_dt")
    every = round(output_dt / dt)
    if every < 1 or abs(every * dt - output_dt) > 1e-9 * output_dt:
        raise ParameterError(f"output_dt = {output_dt!r} s: must be a whole multiple of the "
                             f"time step {dt:g} s")

    model = mujoco.MjModel.from_xml_string(to_mjcf(vehicle, terrain, mode=mode, settings=s))
    data = mujoco.MjData(model)
    g = vehicle.geometry
    r, fr = g.wheel_radius, vehicle.tyre.rolling_resistance
    tau_max, v0 = vehicle.drive.max_side_torque, vehicle.drive.no_load_speed
    eps = CoulombOptions().slip_velocity
    joint = [model.joint(n) for n in WHEEL_NAMES]
    wdof = np.array([j.dofadr[0] for j in joint])
    wheel_geom = {model.geom(f"{n}_contact").id: i for i, n in enumerate(WHEEL_NAMES)}
    chassis = model.body("chassis").id
    r_wp = terrain.rotation()
    normal = r_wp[:, 2]
    positions = vehicle.wheel_positions()

    # initial state: plane pose, settled onto its contacts, then the body velocities on the
    # free joint and wheels rolling without slip
    r_wb = r_wp @ rot_z(initial.heading)
    start = r_wp @ np.array([initial.x, initial.y, g.cg_height])
    data.qpos[0:3] = start
    data.qpos[3:7] = _quat(r_wb, mujoco)
    _settle(mujoco, model, data, start, normal, wdof, round(SETTLE_TIME / dt))
    data.qvel[0:3] = r_wb @ np.array([initial.vx, initial.vy, 0.0])
    data.qvel[3:6] = (0.0, 0.0, initial.yaw_rate)  # free joint: angular velocity in body axes
    if mode != "hold":
        for i, (_, y) in enumerate(positions):
            data.qvel[wdof[i]] = (initial.vx - initial.yaw_rate * y) / r
    mujoco.mj_forward(model, data)

    n_steps = max(1, round(duration / dt))
    samples = sorted(set(range(0, n_steps + 1, every)) | {n_steps})
    weight_n = vehicle.weight * math.cos(terrain.slope)
    force6 = np.zeros(6)
    vel6 = np.zeros(6)
    rec_t, rec_cmd, rec_pos, rec_mat, rec_vel, rec_out = [], [], [], [], [], []
    bad_qacc = int(mujoco.mjtWarning.mjWARN_BADQACC)

    def contact_loads() -> np.ndarray:
        n = np.zeros(4)
        for k in range(data.ncon):
            c = data.contact[k]
            i = wheel_geom.get(c.geom1, wheel_geom.get(c.geom2))
            if i is not None:
                mujoco.mj_contactForce(model, data, k, force6)
                n[i] += force6[0]
        return n

    def record(step: int, cmd, n: np.ndarray) -> None:
        mujoco.mj_objectVelocity(model, data, mujoco.mjtObj.mjOBJ_BODY, chassis, vel6, 0)
        w = data.qvel[wdof]
        tau = data.actuator_force if mode != "hold" else np.zeros(4)
        rec_t.append(step * dt)
        rec_cmd.append(cmd)
        rec_pos.append(data.xpos[chassis].copy())
        rec_mat.append(data.xmat[chassis].reshape(3, 3).copy())
        rec_vel.append(vel6.copy())
        rec_out.append((*n, tau[0] + tau[2], tau[1] + tau[3], *w, n.min() / weight_n))

    def check(step: int) -> None:
        t = step * dt
        if data.warning[bad_qacc].number > 0:
            raise SimulationError(f"MuJoCo reported a bad acceleration (unstable) by "
                                  f"t = {t:.6g} s")
        if not (np.all(np.isfinite(data.qpos)) and np.all(np.isfinite(data.qvel))):
            raise SimulationError(f"non-finite MuJoCo state at t = {t:.6g} s")
        if np.max(np.abs(data.qvel)) > MAX_SPEED:
            raise SimulationError(f"diverged: a speed exceeds {MAX_SPEED:g} at t = {t:.6g} s")

    loads = contact_loads()
    window, window_steps = np.zeros(4), 0
    next_sample = iter(samples)
    target = next(next_sample)
    for step in range(n_steps + 1):
        cmd = tuple(float(c) for c in inputs(step * dt))
        w = data.qvel[wdof]
        if mode == "torque":
            for side, (front, rear) in enumerate(_SIDES):
                v = r * (w[front] + w[rear]) / 2
                tau = envelope_clip(cmd[side], v, tau_max, v0)
                data.ctrl[front] = data.ctrl[rear] = tau / 2
        elif mode == "speed":
            for side, (front, rear) in enumerate(_SIDES):
                data.ctrl[front] = data.ctrl[rear] = cmd[side] / r
        if mode != "hold":
            data.qfrc_applied[wdof] = [-fr * loads[i] * r * smooth_sign(w[i] * r, eps)
                                       for i in range(4)]
        if step == target:
            mujoco.mj_forward(model, data)  # actuator forces for this step's controls
            check(step)
            record(step, cmd, window / window_steps if window_steps else loads)
            window, window_steps = np.zeros(4), 0
            target = next(next_sample, None)
        if step == n_steps:
            break
        mujoco.mj_step(model, data)
        loads = contact_loads()
        window += loads
        window_steps += 1

    t = np.array(rec_t)
    pos, mat, vel = np.array(rec_pos), np.array(rec_mat), np.array(rec_vel)
    p_plane = pos @ r_wp
    bx = np.einsum("ji,njk->nik", r_wp, mat)[:, :, 0]  # body x in plane axes
    heading = np.unwrap(np.arctan2(bx[:, 1], bx[:, 0]))
    v_plane = vel[:, 3:6] @ r_wp
    c, sn = np.cos(heading), np.sin(heading)
    velocity = np.column_stack([c * v_plane[:, 0] + sn * v_plane[:, 1],
                                -sn * v_plane[:, 0] + c * v_plane[:, 1], vel[:, 0:3] @ normal])
    states = np.column_stack([p_plane[:, :2], heading, velocity])
    if not np.all(np.isfinite(states)):
        raise SimulationError("non-finite state in the MuJoCo solution")
    pose = np.column_stack([pos, rpy_from_matrix(mat)])
    out = np.array(rec_out)
    outputs = {n: out[:, i] for i, n in enumerate(OUTPUT_NAMES)}
    layout = mass_layout(vehicle)
    return Trajectory(
        t=t, states=states, state_names=STATE_NAMES, state_units=STATE_UNITS,
        inputs=np.array(rec_cmd), outputs=outputs, pose=pose, plane_xy=states[:, :2],
        heading=heading, velocity=velocity, vehicle=vehicle, terrain=terrain, model="mujoco",
        scenario=sc.name if sc else None, events=liftoff_intervals(t, outputs),
        settings={"method": f"mujoco {mujoco.__version__} {s.integrator}", "rtol": math.nan,
                  "atol": math.nan, "dt": dt, "output_dt": output_dt, "evaluations": n_steps,
                  "contact": dataclasses.asdict(s), "wheel_mass": layout.wheel_mass,
                  "inertia_adjusted": layout.adjusted,
                  "vehicle_inertia": np.diag(layout.vehicle_inertia).tolist(),
                  "gravity": STANDARD_GRAVITY, "inputs": inputs.describe()})
