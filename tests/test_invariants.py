"""Tier 2 and 3: invariants and singular points."""

import math

import numpy as np
import pytest

import skidsteer as ss
from skidsteer.physics.contact import MODE_CODES


def test_mirrored_torques_give_a_mirrored_path(p3at, fast_backend):
    a = ss.simulate(p3at, inputs=ss.ConstantTorque(-5.0, 9.0), duration=3.0,
                    backend=fast_backend)
    b = ss.simulate(p3at, inputs=ss.ConstantTorque(9.0, -5.0), duration=3.0,
                    backend=fast_backend)
    # same sample times; mirror about the x axis: y -> -y, yaw -> -yaw. 1e-6 m: solver rtol.
    np.testing.assert_allclose(b.state("x"), a.state("x"), atol=1e-6)
    np.testing.assert_allclose(b.state("y"), -a.state("y"), atol=1e-6)
    np.testing.assert_allclose(b.state("yaw"), -a.state("yaw"), atol=1e-6)
    assert abs(a.state("yaw")[-1]) > 0.5  # it really turned


_TIGHT = {"rtol": 1e-9, "atol": 1e-12}  # so that 1e-6 m tests the physics, not the solver


@pytest.fixture(scope="module")
def unrotated(p3at, fast_backend):
    return ss.simulate(p3at, inputs=ss.ConstantTorque(-5.0, 9.0), duration=3.0,
                       backend=fast_backend, **_TIGHT)


@pytest.mark.parametrize("heading", [0.7, -2.0, math.pi])
def test_rotating_the_start_heading_on_flat_ground_rotates_the_path(p3at, fast_backend,
                                                                    unrotated, heading):
    ref = unrotated
    rot = ss.simulate(p3at, inputs=ss.ConstantTorque(-5.0, 9.0), duration=3.0,
                      initial=ss.InitialState(heading=heading), backend=fast_backend,
                      **_TIGHT)
    c, s = math.cos(heading), math.sin(heading)
    expected = ref.plane_xy @ np.array([[c, s], [-s, c]])
    np.testing.assert_allclose(rot.plane_xy, expected, atol=1e-6)  # 1e3 x solver rtol
    np.testing.assert_allclose(rot.state("yaw") - heading, ref.state("yaw"), atol=1e-6)


@pytest.mark.parametrize("initial,terrain", [
    (ss.InitialState(vx=1.0, vy=0.3, yaw_rate=2.0), ss.FLAT),
    (ss.InitialState(vx=-0.5, yaw_rate=-4.0), ss.FLAT),
    (ss.InitialState(yaw_rate=3.0), ss.FLAT),  # spin in place
])
def test_kinetic_energy_never_rises_without_drive(p3at, initial, terrain):
    tr = ss.simulate(p3at, inputs=ss.ConstantTorque(0.0, 0.0), duration=3.0, initial=initial,
                     terrain=terrain)
    m, izz = p3at.mass.mass, p3at.mass.izz
    v = tr.velocity
    ke = 0.5 * m * (v[:, 0] ** 2 + v[:, 1] ** 2) + 0.5 * izz * v[:, 2] ** 2
    # allow the solver's relative error per sample (rtol 1e-6) of the initial energy
    assert np.all(np.diff(ke) <= 1e-6 * ke[0])
    assert ke[-1] < 1e-6 * ke[0]  # friction brings it to rest
    assert tr.outputs["stuck"][-1] == 1.0


def test_halving_the_tolerance_moves_the_straight_distance_little(p3at):
    a = ss.simulate(p3at, "straight")
    b = ss.simulate(p3at, "straight", rtol=a.settings["rtol"] / 2, atol=a.settings["atol"] / 2)
    assert abs(b.distance() - a.distance()) < 0.005 * a.distance()


def test_fixed_step_rk4_agrees_with_the_adaptive_path_or_refuses(p3at):
    """RK4 at 1 ms on the straight run passes its accuracy guard and agrees with the adaptive
    run within 1 mm (the issue's bound, far above either's error); at 50 ms the guard refuses
    the run (issue 10: never silently wrong) and says which step it would accept."""
    a = ss.simulate(p3at, "straight")
    b = ss.simulate(p3at, "straight", method="RK4", dt=1e-3)
    np.testing.assert_allclose(b.plane_xy, a.plane_xy, atol=1e-3)
    with pytest.raises(ss.SimulationError, match="too large.*use dt <="):
        ss.simulate(p3at, "straight", method="RK4", dt=0.05)


def _runs(scenario, model):
    """The model takes the scenario's inputs and its ground (the plane models: one plane)."""
    m = ss.MODELS[model]
    return scenario.inputs.mode in m.modes and (scenario.terrain.is_plane
                                                or getattr(m, "any_terrain", False))


@pytest.mark.parametrize("name,model", [(n, m) for n in sorted(ss.SCENARIOS)
                                        for m in sorted(ss.MODELS)
                                        if _runs(ss.SCENARIOS[n], m)])
def test_no_nan_at_the_start_of_every_scenario(p3at, name, model):
    sc = ss.SCENARIOS[name]
    m = ss.MODELS[model]
    params = m.params(p3at, sc.terrain, None)
    x0 = m.initial_state(sc.initial, sc.terrain, p3at)
    c = sc.inputs(0.0)
    xdot, out = m.rhs(list(x0), c[0], c[1], MODE_CODES[sc.inputs.mode], params)
    # NaN only where a quantity does not exist (motor current of a prescribed wheel speed)
    assert all(math.isfinite(v) for v in xdot)
    named = dict(zip(m.output_names, out))
    assert all(math.isfinite(v) for k, v in named.items() if not k.startswith("current"))


@pytest.mark.parametrize("name", sorted(ss.SCENARIOS))
def test_every_scenario_runs_finite(p3at, name, fast_backend):
    sc = ss.SCENARIOS[name]
    model = next(m for m in ("coulomb", "slip", "body3d") if _runs(sc, m))
    # body3d's terrain runs take minutes in plain Python: its fastest backend
    tr = ss.simulate(p3at, name, model=model,
                     backend=fast_backend if model == "body3d" else "scipy")
    assert np.all(np.isfinite(tr.states)) and np.all(np.isfinite(tr.pose))
    assert tr.t[-1] == pytest.approx(sc.duration)


def test_no_nan_at_rest_and_in_a_spin_in_place(p3at):
    rest = ss.simulate(p3at, inputs=ss.ConstantTorque(0.0, 0.0), duration=2.0)
    assert np.all(rest.states == 0.0)
    spin = ss.simulate(p3at, inputs=ss.ConstantTorque(-9.0, 9.0), duration=3.0,
                       initial=ss.InitialState(yaw_rate=1.0))
    assert np.all(np.isfinite(spin.states)) and np.all(np.isfinite(spin.pose))
    assert abs(spin.state("wz")).max() > 0.5


def test_spin_in_place_of_a_symmetric_robot_keeps_its_cg(p3at):
    """With the CG midway between the axles the lateral Coulomb forces of a spin cancel, so
    the CG stays put (1 µm: solver round-off). The real preset (a ≠ b) does drift: the
    heavier rear axle's µN_r outweighs the front's µN_f."""
    v = p3at.with_changes(**{"geometry.cg_to_front_axle": 0.13,
                             "geometry.cg_to_rear_axle": 0.13})
    spin = ss.simulate(v, inputs=ss.ConstantTorque(-9.0, 9.0), duration=3.0,
                       initial=ss.InitialState(yaw_rate=1.0))
    assert np.abs(spin.plane_xy).max() < 1e-6
    assert abs(spin.state("yaw")[-1]) > 1.0


def test_solver_failure_is_a_clear_exception(p3at):
    with pytest.raises(ss.SimulationError, match="stalled"):
        ss.simulate(p3at, "straight", model="thesis-listing", max_evaluations=2000)
    # the advice fits the method: a stiff one is suggested only to a run on a non-stiff one
    with pytest.raises(ss.SimulationError, match=r"or use a stiff method such as 'LSODA'"):
        ss.simulate(p3at, "straight", model="slip", method="RK45", max_evaluations=200)
    with pytest.raises(ss.SimulationError, match=r"\(raise max_evaluations\)$"):
        ss.simulate(p3at, "straight", model="slip", method="LSODA", max_evaluations=200)


def test_lift_off_is_detected_and_can_stop_the_run(p3at):
    # The preset's wheelie threshold b·g/h (4.96 m/s²) equals its traction limit µ·g (4.96);
    # a higher CG (b·g/h = 3.4 m/s²) lifts the front axle under friction-limited traction.
    v = p3at.with_changes(**{"drive.max_side_torque": 30.0, "drive.no_load_speed": math.inf,
                             "geometry.cg_height": 0.35})
    tr = ss.simulate(v, inputs=ss.PiecewiseTorque((0.0, 0.5), (0.0, 15.0), (0.0, 15.0)),
                     duration=1.0)
    lift = [e for e in tr.events if e.kind == "liftoff"]
    assert lift and lift[0].time == pytest.approx(0.5, abs=0.011)
    assert "[1, 2]" in lift[0].detail  # the front wheels come up under hard acceleration
    # front loads clipped to zero, the total normal load kept
    i = np.searchsorted(tr.t, 0.7)
    assert tr.outputs["N1"][i] == 0.0
    total = sum(tr.outputs[f"N{k}"][i] for k in range(1, 5))
    assert total == pytest.approx(p3at.weight)
    stopped = ss.simulate(v, inputs=ss.PiecewiseTorque((0.0, 0.5), (0.0, 15.0), (0.0, 15.0)),
                          duration=1.0, stop_on_liftoff=True)
    assert stopped.t[-1] == pytest.approx(0.5, abs=1e-6)


def test_regularisation_converges_as_epsilon_shrinks(p3at, fast_backend):
    """The smoothed Coulomb sign is a consistent approximation: halving ε moves the curve
    run's final heading by less each time (the README quotes these headings)."""
    def run(name, eps):
        return ss.simulate(p3at, name, options=ss.ModelOptions(slip_velocity=eps),
                           backend=fast_backend)

    yaw = [run("curve", e).state("yaw")[-1] for e in (0.01, 0.005, 0.0025)]
    assert abs(yaw[2] - yaw[1]) < 0.7 * abs(yaw[1] - yaw[0])
    straight = [run("straight", e).distance() for e in (0.01, 0.0025)]
    assert abs(straight[1] - straight[0]) < 1e-3 * straight[0]
