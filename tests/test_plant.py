"""The closed-loop plants of :mod:`skidsteer.control.plant` on their own (no controller): what
one zero-order-hold interval does to the state, what a plant reports, what it refuses.
Fast (scipy backend, the plain-Python models, holds of 0.1-1 s), so that mutation testing runs
them (docs/testing.md); the compiled and MuJoCo plants' closed loops are in
``test_control*.py``."""

from __future__ import annotations

import dataclasses
import math
from types import SimpleNamespace

import numpy as np
import pytest

from skidsteer.backends import SimulationError
from skidsteer.control.plant import UNICYCLE, Plant, make_plant
from skidsteer.physics.terrain import FLAT, Plane
from skidsteer.scenarios import InitialState
from skidsteer.vehicle import ParameterError, pioneer3at

V = pioneer3at()
R = V.geometry.wheel_radius
T = V.geometry.track


def _arc(x0, y0, yaw0, v, w, t):
    """The rolling unicycle's exact pose after ``t`` s at speed ``v`` (m/s) and yaw rate ``w``
    (rad/s), w ≠ 0: ``ẋ = v cos ψ``, ``ẏ = v sin ψ``, ``ψ̇ = w`` integrated in closed form
    (Siciliano et al., *Robotics*, 2009, 11.2)."""
    yaw = yaw0 + w * t
    return (x0 + v / w * (np.sin(yaw) - math.sin(yaw0)),
            y0 - v / w * (np.cos(yaw) - math.cos(yaw0)), yaw)


@pytest.mark.parametrize("mode", ["speed", "pid"])
def test_unicycle_hold_is_the_arc_of_its_rim_speeds(mode):
    """A hold of rim speeds (0.3, 0.5) m/s from (1, −2) m, heading 0.3 rad, from t = 2 s to
    3 s: the samples are ``t0, t0 + dt, …, t1`` and the poses the exact arc at
    ``v = (u_l + u_r)/2``, ``ω = (u_r − u_l)/t`` (left slower: a left turn, ω > 0), whatever
    the speed mode; the outputs are the rims commanded, the wheel speeds ``u/r``, the body
    velocity ``(v, 0, ω)``. Tolerance 1e-6 m: RK45 at the plant's rtol 1e-6 over 1 s (the
    arc is smooth: its error is about rtol × the distance, 0.4 m)."""
    p = Plant(V, model="unicycle")
    assert p.name == "unicycle" and p.model is UNICYCLE
    p.check_mode(mode)
    x0 = p.start(InitialState(x=1.0, y=-2.0, heading=0.3), mode)
    np.testing.assert_array_equal(x0, [1.0, -2.0, 0.3])
    t, s, out = p.advance(x0, (0.3, 0.5), mode, 2.0, 3.0, 0.25)
    np.testing.assert_allclose(t, [2.0, 2.25, 2.5, 2.75, 3.0], rtol=0, atol=1e-15)
    v, w = 0.4, 0.2 / T
    x, y, yaw = _arc(1.0, -2.0, 0.3, v, w, t - 2.0)
    np.testing.assert_allclose(s, np.column_stack([x, y, yaw]), rtol=0, atol=1e-6)
    np.testing.assert_array_equal(out, np.tile([0.3, 0.5], (5, 1)))
    assert p.wheel_speeds(s[-1], out[-1], (0.3, 0.5)) == pytest.approx((0.3 / R, 0.5 / R),
                                                                         rel=1e-15)
    cmds = np.array([[0.3, 0.5], [0.5, 0.3], [-0.2, -0.2]])
    np.testing.assert_allclose(p.body_velocity(s[:3], cmds),
                               [[v, 0, w], [v, 0, -w], [-0.2, 0, 0]], rtol=1e-15, atol=1e-17)
    # the first observation: the rims at rest under no command
    np.testing.assert_array_equal(p.initial_outputs(x0, mode), [0.0, 0.0])


def test_unicycle_refuses_torque_and_a_hold_without_outputs_is_the_same_motion():
    """The kinematic plant takes rim speeds only (a torque needs dynamics): the refusal names
    the mode, the plant and what it takes. ``outputs=False`` returns the same states and no
    outputs (the Gymnasium environment's path)."""
    p = Plant(model="unicycle")
    with pytest.raises(ParameterError, match=r"'torque'.*'unicycle'.*\['speed', 'pid'\]"):
        p.check_mode("torque")
    x0 = p.start(InitialState(), "speed")
    t, s, out = p.advance(x0, (0.2, 0.2), "speed", 0.0, 0.5, 0.1)
    t2, s2, none = p.advance(x0, (0.2, 0.2), "speed", 0.0, 0.5, 0.1, outputs=False)
    assert none is None and out.shape == (6, 2) and np.array_equal(t2, t)
    np.testing.assert_array_equal(s2, s)
    # straight at 0.2 m/s: x = 0.2 t (RK45 is exact on a linear motion up to rounding)
    np.testing.assert_allclose(s[:, 0], 0.2 * t, rtol=0, atol=1e-12)
    np.testing.assert_allclose(s[:, 1:], 0.0, atol=1e-15)


def test_a_non_finite_command_is_refused_with_its_time():
    p = Plant(model="unicycle")
    x0 = p.start(InitialState(), "speed")
    for cmd in ((math.nan, 0.1), (0.1, math.inf)):
        with pytest.raises(SimulationError, match=r"non-finite command .* at t = 1\.5 s"):
            p.advance(x0, cmd, "speed", 1.5, 2.0, 0.1)


def test_a_hold_carries_the_full_state_into_the_next():
    """The coulomb model (its PI integrals among the states) driven by prescribed rims
    (0.2, 0.4) m/s from rest: two holds of 0.25 s, the second started from the first's last
    state, are the same physics as one hold of 0.5 s (an adaptive solver restarted at 0.25 s
    takes other steps: equal within 10 × its tolerances, 1e-5 in each state)."""
    p = Plant(V, model="coulomb")
    x0 = p.start(InitialState(), "speed")
    _, one, _ = p.advance(x0, (0.2, 0.4), "speed", 0.0, 0.5, 0.25)
    _, a, _ = p.advance(x0, (0.2, 0.4), "speed", 0.0, 0.25, 0.25)
    _, b, _ = p.advance(a[-1], (0.2, 0.4), "speed", 0.25, 0.5, 0.25)
    np.testing.assert_allclose(a[-1], one[1], rtol=0, atol=1e-5)
    np.testing.assert_allclose(b[-1], one[2], rtol=0, atol=1e-5)
    assert one[2][5] > 0.1  # it turned left (the right rim faster): the test can fail


def test_prescribed_rims_are_reported_as_delivered_and_the_body_velocity_is_the_models():
    """Prescribed rim speeds (0.25, 0.35) m/s on the coulomb model from rest: the plant reports
    the wheel speeds the contacts met, the commanded rims over r, whatever the model's own
    states; the body velocity is the model's ``vx, vy, wz`` states (body axes). The robot
    drives off forward and turns left (the right rim faster)."""
    p = Plant(V, model="coulomb")
    x0 = p.start(InitialState(), "speed")
    _, s, out = p.advance(x0, (0.25, 0.35), "speed", 0.0, 0.5, 0.1)
    names = p.model.state_names
    for k in (1, -1):
        assert p.wheel_speeds(s[k], out[k], (0.25, 0.35)) == pytest.approx(
            (0.25 / R, 0.35 / R), rel=1e-12)
    bv = p.body_velocity(s, np.tile([0.25, 0.35], (len(s), 1)))
    cols = [names.index(n) for n in ("vx", "vy", "wz")]
    np.testing.assert_array_equal(bv, s[:, cols])
    assert s[-1, names.index("vx")] > 0.2 and s[-1, names.index("wz")] > 0.1


def test_slip_wheels_under_torque_report_their_own_spin():
    """The slip model under equal side torques of 1 N·m from rest on flat ground: the wheel
    speeds reported are the rim speeds the contacts met, which for the slip model are its
    wheel states ``ω`` (rad/s) times r, so they equal its ``omega_*`` states; the run is
    straight (equal torques on a symmetric robot: no yaw to 1e-9 rad/s) and the wheels spin up
    forward."""
    p = Plant(V, model="slip")
    p.check_mode("torque")
    x0 = p.start(InitialState(), "torque")
    _, s, out = p.advance(x0, (1.0, 1.0), "torque", 0.0, 0.1, 0.05)
    names = p.model.state_names
    wl, wr = p.wheel_speeds(s[-1], out[-1], (1.0, 1.0))
    assert wl == pytest.approx(s[-1, names.index("omega_left")], rel=1e-12)
    assert wr == pytest.approx(s[-1, names.index("omega_right")], rel=1e-12)
    assert wl > 0 and abs(s[-1, names.index("wz")]) < 1e-9


@pytest.mark.parametrize("model", ["coulomb", "slip"])
@pytest.mark.parametrize("slope_deg", [0.0, 12.0])
def test_the_first_observation_is_the_robot_at_rest_on_its_terrain(model, slope_deg):
    """At rest with the rims held still (speed mode, no command) on a plane of slope α, facing
    uphill: the normal loads carry ``m g cos α`` (the plane's normal component of the weight)
    and the contacts' forces along the slope hold ``m g sin α`` (static equilibrium,
    ΣFx = m g sin α, ΣFy = 0); on flat ground there is no traction at all. To 1e-6 of m g: the
    sliding loads' fixed point stops at 1e-12 g, the stick solve is exact."""
    terrain = Plane(slope=math.radians(slope_deg))
    p = Plant(V, terrain, model=model)
    assert p.terrain is terrain
    x0 = p.start(InitialState(), "speed")
    out = p.initial_outputs(x0, "speed")
    o = dict(zip(p.model.output_names, out))
    a = math.radians(slope_deg)
    mg = V.weight
    n = sum(o[f"N{i}"] for i in (1, 2, 3, 4))
    fx = sum(o[f"Fx{i}"] for i in (1, 2, 3, 4))
    fy = sum(o[f"Fy{i}"] for i in (1, 2, 3, 4))
    assert n == pytest.approx(mg * math.cos(a), rel=1e-6)
    assert fx == pytest.approx(mg * math.sin(a), abs=1e-6 * mg)
    assert abs(fy) < 1e-6 * mg
    assert o["rim_left"] == 0.0 and o["rim_right"] == 0.0


def test_every_model_with_wheel_states_reports_its_rims():
    """``Plant.wheel_speeds`` reads the rim outputs: every registered model with wheel states
    (``omega_*``) has them, so none needs its wheel states read instead."""
    from skidsteer.models import MODELS
    from skidsteer.models import get as get_model

    with_wheels = [n for n in MODELS if "omega_left" in get_model(n).state_names]
    assert "slip" in with_wheels
    for name in with_wheels:
        assert {"rim_left", "rim_right"} <= set(get_model(name).output_names), name


def test_a_model_without_rim_outputs_has_no_wheel_speeds():
    """The thesis listing's model has no wheel states and no rim outputs: NaN, not a guess."""
    p = Plant(model="thesis-listing")
    x0 = p.start(InitialState(), "torque")
    out = p.initial_outputs(x0, "torque")
    wl, wr = p.wheel_speeds(x0, out, (0.0, 0.0))
    assert math.isnan(wl) and math.isnan(wr)


def test_defaults_and_tolerances():
    """Plant() is the slip model of the Pioneer 3-AT on flat ground on scipy at the model's
    own tolerances; given tolerances are used as floats."""
    p = Plant()
    assert p.vehicle.name == pioneer3at().name and p.terrain is FLAT
    assert p.name == "slip" and p.backend == "scipy" and p.options is None
    assert (p.rtol, p.atol) == p.model.tolerances
    q = Plant(model="coulomb", rtol=1e-4, atol=1e-7)
    assert (q.rtol, q.atol) == (1e-4, 1e-7) and isinstance(q.rtol, float)
    np.testing.assert_array_equal(q.initial_state(InitialState(x=2.0, heading=0.1))[:3],
                                  [2.0, 0.0, 0.1])
    # integer initial values give a float state (the unicycle's own array of them would be
    # integers: a state changed in place, x0[2] += 0.1, would then lose its fraction)
    x0 = Plant(model="unicycle").start(InitialState(x=1, y=2, heading=0), "speed")
    assert x0.dtype == np.float64
    x0[2] += 0.1
    assert x0[2] == 0.1


def test_tight_tolerances_reach_the_hold():
    """The plant integrates at the tolerances it is given: the unicycle's 4 s arc (1.6 m at
    0.4 m/s) at rtol 1e-10, atol 1e-12 is the exact arc within 1e-8 m (RK45's global error is
    of the order of rtol times the distance travelled, 1.6e-10 m; measured 9e-10 m, so the
    bound has a margin of 10). At solve_ivp's default tolerances (rtol 1e-3, atol 1e-6) the
    same arc is off by 4.5e-4 m, at the default atol alone by 7.8e-6 m."""
    p = Plant(V, model="unicycle", rtol=1e-10, atol=1e-12)
    x0 = p.start(InitialState(x=1.0, y=-2.0, heading=0.3), "speed")
    t, s, _ = p.advance(x0, (0.3, 0.5), "speed", 0.0, 4.0, 0.5)
    x, y, yaw = _arc(1.0, -2.0, 0.3, 0.4, 0.2 / T, t)
    np.testing.assert_allclose(s, np.column_stack([x, y, yaw]), rtol=0, atol=1e-8)


def test_the_first_observation_of_a_moving_robot_is_its_mode_s():
    """The slip model rolling at 0.5 m/s and 0.3 rad/s (wheels rolling without slip: each
    side's rim speed ``v_x ∓ w_z t/2``): with no command under prescribed rim speeds the rims
    are the command, 0, whatever the wheel states; under torque the rims are the wheel states
    ``ω r``, ``v_x ∓ w_z t/2`` (to 1e-12 m/s: one multiplication and one division by r)."""
    p = Plant(V, model="slip")
    x0 = p.start(InitialState(vx=0.5, yaw_rate=0.3), "speed")
    names = p.model.output_names
    rims = [names.index("rim_left"), names.index("rim_right")]
    np.testing.assert_array_equal(p.initial_outputs(x0, "speed")[rims], [0.0, 0.0])
    np.testing.assert_allclose(p.initial_outputs(x0, "torque")[rims],
                               [0.5 - 0.3 * T / 2, 0.5 + 0.3 * T / 2], rtol=0, atol=1e-12)


def test_looser_tolerances_move_the_run_within_them():
    """The plant integrates at its own tolerances: the coulomb hold at rtol 1e-3 differs from
    the one at 1e-8 (the solver took other steps) but by less than 1e-3 relative, the looser
    tolerance's bound."""
    runs = []
    for rtol in (1e-3, 1e-8):
        p = Plant(V, model="coulomb", rtol=rtol, atol=rtol * 1e-3)
        x0 = p.start(InitialState(), "speed")
        runs.append(p.advance(x0, (0.3, 0.3), "speed", 0.0, 0.3, 0.3)[1][-1])
    x_loose, x_tight = runs[0][0], runs[1][0]
    assert x_loose != x_tight
    assert abs(x_loose - x_tight) < 1e-3 * abs(x_tight)


def test_bad_plants_are_named():
    import re

    with pytest.raises(ParameterError, match="^" + re.escape(
            "backend = 'mujoco': Plant takes ['scipy', 'compiled']; for 'mujoco' use "
            "MujocoPlant (or make_plant)") + "$"):
        Plant(backend="mujoco")
    with pytest.raises(ParameterError, match=r"backend = 'gpu': Plant takes \['scipy', "
                                             r"'compiled'\]"):
        Plant(backend="gpu")
    with pytest.raises(ParameterError, match="^" + re.escape(
            "model = 'unicycle' with backend = 'mujoco': the unicycle is a kinematic plant; "
            "MuJoCo runs 'slip' or 'coulomb'") + "$"):
        make_plant(model="unicycle", backend="mujoco")
    p = Plant(model="coulomb")
    with pytest.raises(ParameterError, match=r"command mode 'drift': model 'coulomb' takes "
                                             r"\['torque', 'hold', 'speed', 'pid'\]"):
        p.check_mode("drift")


def test_make_plant_picks_by_backend():
    terrain = Plane(slope=0.1)
    w = V.with_changes(**{"tyre.friction_coefficient": 0.7})  # not the (cached) preset
    p = make_plant(w, terrain, model="coulomb", backend="compiled")
    assert isinstance(p, Plant) and p.backend == "compiled" and p.name == "coulomb"
    assert p.vehicle is w and p.terrain is terrain
    assert make_plant(w, model="coulomb").vehicle is w
    q = make_plant()
    assert isinstance(q, Plant) and q.backend == "scipy" and q.name == "slip"
    pytest.importorskip("mujoco")
    from skidsteer.control.plant import MujocoPlant

    m = make_plant(w, terrain, model="coulomb", backend="mujoco")
    assert isinstance(m, MujocoPlant) and m.name == "coulomb" and m.terrain is terrain
    assert m.vehicle is w


def test_mujoco_plant_reports_each_sides_wheels_and_refuses_what_it_cannot_do():
    """The MuJoCo plant (one live MjData): a 0.3 s hold of rim speeds (0.2, 0.4) m/s under the
    PI loop. Each side's wheel speed (states 6, 7, rad/s) is the mean of its two chained
    wheels (w1, w3 left; w2, w4 right: FL, FR, RL, RR), the right side faster; the body
    velocity is the states ``vx, vy, wz``; the geometry gives the plane pose and the world pose
    (X, Y, Z, roll, pitch, yaw: states 8-13). What it cannot do is refused with the reason:
    advancing before start or in another mode, from another state, at another time, at an
    output step that is not a whole number of MuJoCo steps, a non-finite command, and the PI
    loop on a vehicle without a motor table."""
    pytest.importorskip("mujoco")
    from skidsteer.backends.mujoco import OUTPUT_NAMES
    from skidsteer.control.plant import MUJOCO_STATE_NAMES, MujocoPlant

    p = MujocoPlant(V)
    assert p.name == "slip" and p.model.modes == ("pid", "speed", "torque")
    assert MujocoPlant().vehicle.name == V.name
    with pytest.raises(SimulationError, match=r"advance in mode 'pid' before start\(\) in it"):
        p.advance(np.zeros(14), (0.2, 0.4), "pid", 0.0, 0.1, 0.05)
    x0 = p.start(InitialState(), "pid")
    assert len(x0) == len(MUJOCO_STATE_NAMES) and p.initial_outputs(x0, "pid") is not None
    t, s, out = p.advance(x0, (0.2, 0.4), "pid", 0.0, 0.3, 0.05)
    np.testing.assert_allclose(t, 0.05 * np.arange(7), atol=1e-12)
    w = {i: out[:, OUTPUT_NAMES.index(f"w{i}")] for i in (1, 2, 3, 4)}
    np.testing.assert_allclose(s[:, 6], (w[1] + w[3]) / 2, rtol=1e-12)
    np.testing.assert_allclose(s[:, 7], (w[2] + w[4]) / 2, rtol=1e-12)
    wl, wr = p.wheel_speeds(s[-1], out[-1], (0.2, 0.4))
    assert (wl, wr) == (s[-1, 6], s[-1, 7]) and 0 < wl < wr
    np.testing.assert_array_equal(p.body_velocity(s, None), s[:, 3:6])
    xy, heading, pose, vel = p.model.geometry(s, p.terrain, V)
    np.testing.assert_array_equal(pose, s[:, 8:14])
    np.testing.assert_array_equal(vel, s[:, 3:6])
    np.testing.assert_array_equal(xy, s[:, :2])
    np.testing.assert_array_equal(heading, s[:, 2])
    with pytest.raises(SimulationError, match=r"advance in mode 'speed' before start"):
        p.advance(s[-1], (0.2, 0.4), "speed", 0.3, 0.4, 0.05)
    with pytest.raises(SimulationError, match=r"at t = 0\.3 s, asked to advance from 0\.2 s"):
        p.advance(s[-1], (0.2, 0.4), "pid", 0.2, 0.4, 0.05)
    with pytest.raises(ParameterError, match=r"output_dt = 0\.0123 s: must be a whole multiple"):
        p.advance(s[-1], (0.2, 0.4), "pid", 0.3, 0.4, 0.0123)
    with pytest.raises(ParameterError, match=r"must be a whole multiple"):
        p.advance(s[-1], (0.2, 0.4), "pid", 0.3, 0.4, 1e-5)  # under one MuJoCo step
    for cmd in ((math.nan, 0.1), (0.1, math.inf)):
        with pytest.raises(SimulationError, match=r"non-finite command .* at t = 0\.3 s"):
            p.advance(s[-1], cmd, "pid", 0.3, 0.4, 0.05)
    with pytest.raises(SimulationError, match="MuJoCo plant: cannot restart from a given "
                                              "state; advance from the state it returned "
                                              "last"):
        p.advance(list(s[-2]), (0.2, 0.4), "pid", 0.3, 0.4, 0.05)
    bare = MujocoPlant(dataclasses.replace(V, motor=None))
    for mode in ("pid", "torque"):
        with pytest.raises(ParameterError, match=rf"has no \[motor\] table, which mode "
                                                 rf"'{mode}' of the MuJoCo plant needs"):
            bare.check_mode(mode)
    bare.check_mode("speed")
    env = MujocoPlant(V, model="coulomb")
    assert env.model.modes == ("speed", "torque")
    env.check_mode("torque")  # the envelope needs no motor table
    with pytest.raises(ParameterError, match=r"command mode 'pid': the MuJoCo plant with "
                                             r"drive 'envelope' takes \['speed', 'torque'\]"):
        env.check_mode("pid")


def test_the_plant_passes_its_options_vehicle_and_method_on(monkeypatch):
    """The model options reach the model's parameters (a 2 mm/s ε is not the default), the
    plant's vehicle reaches the model's mode check (coulomb's PI needs the [motor] gains),
    and each hold is integrated by the model's own method for the mode (coulomb under
    prescribed rims: LSODA, not solve_ivp's default RK45)."""
    from skidsteer.models import ModelOptions
    from skidsteer.models import get as get_model

    opts = ModelOptions(slip_velocity=0.002)
    p = Plant(V, model="coulomb", options=opts)
    assert p.options is opts
    coulomb = get_model("coulomb")
    assert p.params == coulomb.params(V, FLAT, opts) != coulomb.params(V, FLAT, None)
    with pytest.raises(ParameterError, match=r"has no \[motor\] table"):
        Plant(dataclasses.replace(V, motor=None), model="coulomb").check_mode("pid")
    import scipy.integrate

    methods = []
    real = scipy.integrate.solve_ivp

    def spy(*args, **kwargs):
        methods.append(kwargs.get("method", "RK45"))
        return real(*args, **kwargs)

    monkeypatch.setattr(scipy.integrate, "solve_ivp", spy)
    x0 = p.start(InitialState(), "speed")
    p.advance(x0, (0.2, 0.2), "speed", 0.0, 0.1, 0.05)
    p.advance(x0, (0.0, 0.0), "hold", 0.0, 0.1, 0.05)  # held rims: RK45
    assert methods == [coulomb.method_for("speed", V), coulomb.method_for("hold", V)] == [
        "LSODA", "RK45"]


def test_a_failed_or_non_finite_hold_is_named(monkeypatch):
    """A model whose derivative is NaN gives NaN states: refused with the hold's interval;
    a solver that fails says where and why (solve_ivp's own status and message)."""
    p = Plant(V, model="coulomb")
    x0 = p.start(InitialState(), "speed")
    model = p.model

    class NaNModel:
        def __getattr__(self, name):
            return getattr(model, name)

        def rhs(self, y, cl, cr, code, params):
            d, o = model.rhs(y, cl, cr, code, params)
            return tuple(math.nan for _ in d), o

    p.model = NaNModel()
    with pytest.raises(SimulationError, match=r"non-finite state between 0\.5 s and 0\.8 s"):
        p.advance(x0, (0.3, 0.3), "speed", 0.5, 0.8, 0.1)
    p.model = model
    import scipy.integrate

    def failing(fun, span, y0, **kwargs):  # two steps taken, the third failed
        return SimpleNamespace(status=-1, t=np.array([span[0], 0.6, 0.625]),
                               message="step too small")

    monkeypatch.setattr(scipy.integrate, "solve_ivp", failing)
    with pytest.raises(SimulationError, match=r"solver failed at t = 0\.625 s: step too small"):
        p.advance(x0, (0.3, 0.3), "speed", 0.5, 0.8, 0.1)


def test_mujoco_plant_samples_each_hold_on_its_own_grid():
    """The MuJoCo plant names its states (:data:`MUJOCO_STATE_NAMES`, one per column); an
    output step of one MuJoCo step (1 ms) samples every step; a second hold returns its own
    samples only (its start, the run's multiples of its output step, its end), each row's world pose that sample's (on flat ground the world frame is the
    plane's: X, Y = x, y and the world yaw the heading, to round-off) and each side's wheel
    speed the mean of that sample's chained wheels. An output step off a whole number of
    MuJoCo steps by 3e-9 of itself is refused (the allowed slack is 1e-9 of it: round-off),
    one off by 1e-12 of itself is taken."""
    pytest.importorskip("mujoco")
    from skidsteer.backends.mujoco import OUTPUT_NAMES
    from skidsteer.control.plant import MUJOCO_STATE_NAMES, MujocoPlant
    from skidsteer.views.export import ContactSettings

    dt = ContactSettings().timestep
    assert dt == 0.001
    p = MujocoPlant(V)
    assert p.model.state_names == MUJOCO_STATE_NAMES
    x0 = p.start(InitialState(), "pid")
    t, s, out = p.advance(x0, (0.2, 0.4), "pid", 0.0, 5 * dt, dt)
    np.testing.assert_allclose(t, dt * np.arange(6), rtol=0, atol=1e-15)
    assert s.shape == (6, len(MUJOCO_STATE_NAMES)) and len(out) == 6
    with pytest.raises(ParameterError, match=r"must be a whole multiple of the MuJoCo time"):
        p.advance(s[-1], (0.2, 0.4), "pid", 5 * dt, 0.105, 0.05 * (1 + 3e-9))
    t, s, out = p.advance(s[-1], (0.2, 0.4), "pid", 5 * dt, 0.105, 0.05 * (1 + 1e-12))
    # its start (the first hold's last sample), the run's multiples of 0.05 s, its end
    np.testing.assert_allclose(t, [0.005, 0.05, 0.1, 0.105], rtol=0, atol=1e-12)
    assert len(s) == len(out) == 4 and s[-1, 0] > 0.005  # it drove
    np.testing.assert_allclose(s[:, 8:10], s[:, 0:2], rtol=0, atol=1e-12)
    np.testing.assert_allclose(s[:, 13], s[:, 2], rtol=0, atol=1e-12)
    w = {i: out[:, OUTPUT_NAMES.index(f"w{i}")] for i in (1, 2, 3, 4)}
    np.testing.assert_allclose(s[:, 6], (w[1] + w[3]) / 2, rtol=1e-12)
    np.testing.assert_allclose(s[:, 7], (w[2] + w[4]) / 2, rtol=1e-12)


def test_mujoco_coulomb_plant_drives_through_the_torque_envelope():
    """``model="coulomb"``: MuJoCo runs the torque envelope, not the motor. A side torque
    command within the envelope is delivered as it is (2 N·m); one above it (12 N·m) is cut to
    the envelope ``min(τ_max, τ_max (1 − ω r/v₀))`` at the side's wheel speed ω (the
    Pioneer's τ_max = 10 N·m, v₀ = 1 m/s; the DC motor's curve, Siciliano et al., 2009,
    9.5), to round-off. The motor law would deliver neither (gear losses and friction)."""
    pytest.importorskip("mujoco")
    from skidsteer.backends.mujoco import OUTPUT_NAMES
    from skidsteer.control.plant import MujocoPlant

    p = MujocoPlant(V, model="coulomb")
    x0 = p.start(InitialState(), "torque")
    _, s, out = p.advance(x0, (2.0, 12.0), "torque", 0.0, 0.3, 0.05)
    tmax, v0 = V.drive.max_side_torque, V.drive.no_load_speed
    assert (tmax, v0) == (10.0, 1.0)
    np.testing.assert_array_equal(out[:, OUTPUT_NAMES.index("tau_left")], 2.0)
    right = np.minimum(tmax, tmax * (1 - s[:, 7] * R / v0))
    np.testing.assert_allclose(out[:, OUTPUT_NAMES.index("tau_right")], right, rtol=1e-12)
    assert s[-1, 7] * R > 0.05  # the right side sped up: the envelope's cut is seen


def test_mujoco_plant_that_goes_unstable_says_so(monkeypatch):
    """MuJoCo's "Nan, Inf or huge value" warning during a hold (a 1e27 N·m command inside a
    1e30 N·m envelope, past the vehicle file's bound, which is lifted here as in
    ``test_mujoco.py``) ends the hold with a SimulationError carrying MuJoCo's message."""
    pytest.importorskip("mujoco")
    from skidsteer.control.plant import MujocoPlant

    monkeypatch.setattr("skidsteer.vehicle.params.MAX_TORQUE_WEIGHTS", math.inf)
    wild = V.with_changes(**{"drive.max_side_torque": 1e30})
    p = MujocoPlant(wild, model="coulomb")
    x0 = p.start(InitialState(), "torque")
    with pytest.raises(SimulationError, match="MuJoCo: .*huge value"):
        p.advance(x0, (1e27, 1e27), "torque", 0.0, 0.1, 0.05)
