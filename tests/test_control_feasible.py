"""Issue 24: speed the robot can make, references it can follow, fast MPC, environments.

The tracking runs are :func:`skidsteer.control.track.track` exactly as ``skidsteer track``
and benchmarks/bench_control.py run them (compiled backend, two laps' time, steady state
after the first lap).
"""

import math
import sys

import numpy as np
import pytest

from skidsteer.control import paths as P
from skidsteer.control.limits import steady_turn_state, turn_limits
from skidsteer.physics.terrain import FLAT, Plane
from skidsteer.vehicle import pioneer3at, preset

V = pioneer3at()


def test_turn_table_matches_a_simulated_steady_turn():
    """The table's balance solve is a steady state of the model: started there with the rims
    imposed, the slip model stays there (yaw rate and speed within 1 % after 3 s; a wrong
    balance drifts to another turn within the friction's ~0.01 s time scale)."""
    from skidsteer.physics.drive import PrescribedSpeed
    from skidsteer.scenarios import InitialState
    from skidsteer.simulate import simulate

    x, (ul, ur), _out, ok = steady_turn_state(V, FLAT, 0.5, 0.3)
    assert ok
    tr = simulate(V, inputs=PrescribedSpeed.constant(ul, ur), duration=3.0, model="slip",
                  initial=InitialState(vx=x[3], vy=x[4], yaw_rate=x[5], rim_left=ul,
                                       rim_right=ur),
                  output_dt=0.05, backend="compiled")
    assert tr.velocity[-1, 2] == pytest.approx(0.15, rel=0.01)
    assert tr.velocity[-1, 0] == pytest.approx(0.3, rel=0.01)


def test_turn_limit_is_where_the_motor_runs_out_of_torque():
    """At the table's speed the outer side needs the torque the motor gives at that rim speed
    (TORQUE_HEADROOM of it), at 10 % more speed it needs more than the motor gives: the limit
    is the drive's, found from the model (not a fixed fraction)."""
    from skidsteer.control.limits import TORQUE_HEADROOM, _envelope

    tab = turn_limits(V, FLAT)
    v = float(tab.speed(0.5)[0])
    _, hi = _envelope(V)
    for factor, inside in ((1.0, True), (1.1, False)):
        _x, (_ul, ur), out, _ = steady_turn_state(V, FLAT, 0.5, factor * v)
        tau = out[13]  # tau_right, the outer side of a left turn
        assert bool(tau <= TORQUE_HEADROOM * hi(ur) * (1 + 1e-3)) is inside  # 1e-3: the fixed point's
    assert float(tab.speed(0.0)[0]) > 0.9  # straight: the motor's no-load speed, ~1 m/s


def test_profile_runs_straights_at_the_asked_speed():
    """A rounded square's straights run at the asked 0.5 m/s, its corners slower, under the
    turn table; the old blanket cap ran everything below 0.33 m/s."""
    sq = P.rounded_square(4.0, 0.5)
    ref = P.time_parametrise(sq, V, 0.5, 60.0, limits=turn_limits(V, FLAT))
    k = np.abs(sq.at(ref.s)[3])
    assert ref.v[k == 0].max() == pytest.approx(0.5)
    assert ref.v[k > 0].max() < 0.35


@pytest.mark.parametrize("vehicle, slope_deg, controller, internal, bound", [
    ("pioneer3at", 0.0, "kanayama", None, 0.03),
    ("pioneer3at", 10.0, "caracciolo", None, 0.05),
    ("pioneer3at", 10.0, "kanayama", None, 0.05),
    ("pioneer3at", 10.0, "pure-pursuit", None, 0.05),
    ("pioneer3at", 10.0, "mpc", "unicycle", 0.05),
    ("husky_a200", 0.0, "kozlowski", None, 0.03),
    ("husky_a200", 0.0, "kanayama", None, 0.03),
    ("husky_a200", 0.0, "caracciolo", None, 0.03),
    ("husky_a200", 0.0, "mpc", "unicycle", 0.03)])
def test_lemniscate_at_the_asked_speed_under_the_pi_loop(vehicle, slope_deg, controller,
                                                          internal, bound):
    """Issue 24's figures: asked 0.5 m/s on the PI loop, RMS position error under 3 cm flat
    and 5 cm on 10° (uphill across), Husky under 3 cm (the bounds are the issue's; measured
    1.10, 2.64, 1.73, 2.46, 1.70, 1.52, 2.13, 0.82, 1.21 cm with the steady-turn feed-forward,
    Kanayama's speed schedule and Caracciolo's x₀ at the path's ICR offset; without them
    the 10° and Husky rows missed: 5.4–9.1 cm); the robot's speed reaches the profile's (the P3-AT's motor caps its turns
    near 0.3 m/s, docs/control.md)."""
    from skidsteer.control.track import track

    pytest.importorskip("numba")
    if controller == "mpc":
        pytest.importorskip("casadi")
    res = track("lemniscate", controller, internal_model=internal, vehicle=preset(vehicle),
                slope_deg=slope_deg, speed=0.5, backend="compiled")
    m = res.metrics()
    assert m["rms_position_error_m"] < bound
    assert m["asked_speed_m_s"] == 0.5
    assert m["max_speed_m_s"] > 0.9 * res.reference[:, 3].max()
    assert m["infeasible_segments"] == [] or all(s["kind"] == "run"
                                                 for s in m["infeasible_segments"])


def test_feedforward_is_the_models_steady_sideslip():
    """Along a 1 m circle at 0.5 m/s the Husky's feed-forward rims, imposed on the slip model
    from its steady state, keep it there: yaw rate v κ within 1 % and the CG sliding at the
    feed-forward's sideslip β within 2 % after 3 s (a wrong balance drifts to another turn
    within the friction's ~0.01 s time scale). β is several degrees (the ICR 7 cm ahead of
    the CG): what the course frame turns a kinematic law's heading by."""
    from skidsteer.control.limits import steady_feedforward
    from skidsteer.physics.drive import PrescribedSpeed
    from skidsteer.scenarios import InitialState
    from skidsteer.simulate import simulate

    pytest.importorskip("numba")
    husky = preset("husky_a200")
    ref = P.time_parametrise(P.circle(1.0), husky, 0.5, 30.0)
    ff = steady_feedforward(ref, husky, FLAT)
    i = len(ff.s) // 2
    beta, ul, ur = ff.beta[i], ff.rim_left[i], ff.rim_right[i]
    assert ff.speed[i] == pytest.approx(0.5)
    assert math.degrees(abs(beta)) > 2.0
    tr = simulate(husky, inputs=PrescribedSpeed.constant(ul, ur), duration=3.0, model="slip",
                  initial=InitialState(vx=0.5, vy=0.5 * math.tan(beta), yaw_rate=0.5,
                                       rim_left=ul, rim_right=ur),
                  output_dt=0.05, backend="compiled")
    vx, vy, wz = tr.velocity[-1]
    assert wz == pytest.approx(0.5, rel=0.01)
    assert math.atan2(vy, vx) == pytest.approx(beta, rel=0.02)


def test_mismatched_friction_is_reported_not_silent():
    """With the plant's friction 30 % above the controller's model, Kanayama on the timed
    reference falls metres behind (98 cm RMS): the run must say so, naming the stretch."""
    from skidsteer.control.track import track

    pytest.importorskip("numba")
    res = track("lemniscate", "kanayama", speed=0.5, backend="compiled", mismatch=1.3,
                duration=60.0)
    segs = res.metrics()["infeasible_segments"]
    assert segs and segs[0]["kind"] == "run"
    assert 0 <= segs[0]["s_from_m"] < segs[0]["path_length_m"]
    assert segs[0]["max_lag_m"] > 0.1


def test_retiming_waits_for_a_robot_that_cannot_keep_up():
    """Re-timed, the same mismatched run stays on the path (RMS under a fifth of the timed
    run's) and reports how far behind schedule it is."""
    from skidsteer.control.track import track

    pytest.importorskip("numba")
    kw = {"speed": 0.5, "backend": "compiled", "mismatch": 1.3, "duration": 60.0}
    timed = track("lemniscate", "kanayama", **kw).metrics()
    re = track("lemniscate", "kanayama", retime=True, **kw).metrics()
    assert re["rms_position_error_m"] < 0.2 * timed["rms_position_error_m"]
    assert re["retime_delay_s"] > 1.0
    assert any(s["kind"] == "retimed" for s in re["infeasible_segments"])


def test_mpc_failed_solve_is_reported_and_a_safe_input_applied():
    """An iteration cap of 1 makes IPOPT stop unconverged: every such call is recorded and the
    input applied is the fallback (bounded by the acceleration limit from rest), not the
    unconverged iterate."""
    pytest.importorskip("casadi")
    from skidsteer.control.mpc import MPC
    from skidsteer.control.observe import Observation

    ref = P.time_parametrise(P.lemniscate(2.0), V, 0.3, 20.0)
    mpc = MPC(V, internal_model="dynamic", max_iter=1, nlp_solver="ipopt", codegen=False)
    obs = Observation(t=1.0, x=0.3, y=0.3, yaw=0.7, vx=0.0, vy=0.0, wz=0.0, omega_left=0.0,
                      omega_right=0.0)
    u = mpc(obs, ref)
    assert len(mpc.failures) == 1 and mpc.failures[0]["status"] != "Solve_Succeeded"
    assert u == (0.0, 0.0)  # no plan yet, at rest: stay at rest


@pytest.mark.parametrize("model", ["icr", "dynamic"])
def test_mpc_generated_c_equals_the_python_path(model):
    """The compiled NLP (CasADi code generation, gcc) gives the same inputs as CasADi's
    virtual machine, to 1e-9 m/s over ten warm-started calls."""
    pytest.importorskip("casadi")
    import shutil

    if not (shutil.which("gcc") or shutil.which("cc")):
        pytest.skip("no C compiler")
    from skidsteer.control.mpc import MPC
    from skidsteer.control.observe import Observation

    ref = P.time_parametrise(P.lemniscate(2.0), V, 0.3, 20.0)
    a, b = (MPC(V, internal_model=model, chi=1.57, codegen=c) for c in (False, True))
    assert b.codegen and not a.codegen
    for k in range(10):
        r = ref.at(1.0 + 0.1 * k)
        obs = Observation(t=1.0 + 0.1 * k, x=r.x + 0.02, y=r.y, yaw=r.yaw, vx=r.v, vy=0.0,
                          wz=r.w, omega_left=r.v / 0.11, omega_right=r.v / 0.11)
        np.testing.assert_allclose(a(obs, ref), b(obs, ref), atol=1e-9)


def test_gymnasium_id_after_plain_import():
    """``import skidsteer`` does not import gymnasium, and ``gymnasium.make`` then finds the
    id (a fresh interpreter, so no earlier import registered it)."""
    import subprocess

    pytest.importorskip("gymnasium")
    code = ("import sys, skidsteer; assert 'gymnasium' not in sys.modules; import gymnasium;"
            "e = gymnasium.make('skidsteer/SkidSteer-v0'); e.reset(seed=0);"
            "print(e.unwrapped.plant.backend)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() in ("compiled", "scipy")


def test_check_env_single_and_vectorised():
    gym = pytest.importorskip("gymnasium")
    from gymnasium.utils.env_checker import check_env

    import skidsteer  # noqa: F401

    env = gym.make("skidsteer/SkidSteer-v0", duration=2.0)
    check_env(env.unwrapped, skip_render_check=True)
    vec = gym.make_vec("skidsteer/SkidSteer-v0", num_envs=3,
                       vectorization_mode="vector_entry_point", duration=2.0)
    sync = gym.make_vec("skidsteer/SkidSteer-v0", num_envs=3, vectorization_mode="sync",
                        duration=2.0)
    for v in (vec, sync):  # check_env is for single envs; the vector's own contract here
        assert v.observation_space.shape == (3, 9) and v.action_space.shape == (3, 2)
    oa, _ = vec.reset(seed=3)
    ob, _ = sync.reset(seed=3)
    np.testing.assert_array_equal(oa, ob)
    rng = np.random.default_rng(0)
    for _ in range(25):  # past an episode's end: autoreset as the synchronous version
        act = rng.uniform(-1, 1, (3, 2)).astype(np.float32)
        ra, rb = vec.step(act), sync.step(act)
        for x, y in zip(ra[:4], rb[:4]):
            np.testing.assert_array_equal(x, y)
        assert vec.observation_space.contains(ra[0])
    vec.close()
    sync.close()


def test_slope_table_is_cached_and_direction_dependent():
    tab = turn_limits(V, Plane.from_degrees(10.0, 90.0))
    assert turn_limits(V, Plane.from_degrees(10.0, 90.0)) is tab  # lru_cache
    up = float(tab.speed(0.0, math.pi / 2)[0])  # straight up the slope
    assert 0.3 < up < float(turn_limits(V, FLAT).speed(0.0)[0])  # climbing costs speed


def test_linear_model_about_a_turn_matches_a_turning_step():
    """Issue 24: about straight driving the linear model's yaw response to a turning step was
    26× short. About a steady turn (κ = 0.5 1/m, 0.3 m/s), a ±1 cm/s rim step: the linear
    model's yaw-rate change after 1 s is within 10 % of the nonlinear slip model's."""
    from scipy.integrate import solve_ivp

    from skidsteer.control.linearize import gain_schedule, linearize_turn
    from skidsteer.physics.drive import PrescribedSpeed
    from skidsteer.scenarios import InitialState
    from skidsteer.simulate import simulate

    a, b, x, u = linearize_turn(V, 0.5, 0.3)
    du = np.array([-0.01, 0.01])
    lin = solve_ivp(lambda t, z: a @ z + b @ du, (0, 1.0), np.zeros(len(x)), rtol=1e-8,
                    atol=1e-10)
    tr = simulate(V, inputs=PrescribedSpeed.constant(*(u + du)), duration=1.0, model="slip",
                  initial=InitialState(vx=x[3], vy=x[4], yaw_rate=x[5], rim_left=u[0],
                                       rim_right=u[1]), output_dt=0.05, backend="scipy")
    dw_nl = tr.velocity[-1, 2] - x[5]
    dw_lin = lin.y[5, -1]
    assert abs(dw_nl) > 1e-3  # the step really turns the robot faster
    assert dw_lin == pytest.approx(dw_nl, rel=0.10)
    pytest.importorskip("control")
    fam = gain_schedule(V, [0.2, 0.5], 0.3)
    assert set(fam) == {0.2, 0.5} and fam[0.5][0].nstates == len(x)


def test_icr_ekf_learns_chi_and_the_controller_never_sees_the_true_slide():
    """Pentzer et al.'s ICR EKF in the loop, started at χ = 1 (perfect rolling) on the slip
    plant turning on a circle, with 1 cm / 0.01 rad pose noise and 0.01 rad/s gyro noise:
    after 30 s its χ is within 5 % of the steady-turn table's (1.57; a filter that did not
    learn would stay near 1), and the controller's lateral velocity is the filter's
    ``−x_v ω``, not the plant's."""
    from skidsteer.control.controllers import Kanayama
    from skidsteer.control.estimate import IcrEkf
    from skidsteer.control.loop import run_closed_loop
    from skidsteer.control.observe import Sensor
    from skidsteer.control.plant import Plant

    pytest.importorskip("numba")
    tab = turn_limits(V, FLAT)
    ref = P.time_parametrise(P.circle(1.5), V, 0.3, 30.0, limits=tab)
    ekf = IcrEkf(V, chi=1.0)
    seen = []

    class Spy(Kanayama):
        def __call__(self, obs, r):
            seen.append(obs)
            return super().__call__(obs, r)

    res = run_closed_loop(Spy(), ref, Plant(V, backend="compiled"), output_dt=0.05,
                          sensor=Sensor(noise={"x": 0.01, "y": 0.01, "yaw": 0.01, "wz": 0.01},
                                        seed=2),
                          estimator=ekf, wheel_separation_multiplier=1.0)
    chi_table = float(tab.chi_at(1 / 1.5)[0])
    assert ekf.chi == pytest.approx(chi_table, rel=0.05)
    assert abs(ekf.history[0][1] - 1.0) < 0.05  # it started at perfect rolling
    o = seen[-1]
    ul, ur = o.omega_left * ekf.r, o.omega_right * ekf.r
    w = (ur - ul) / (ekf.z[3] - ekf.z[4])
    assert o.vy == pytest.approx(-ekf.z[5] * w, abs=1e-12)
    assert np.isfinite(res.metrics()["rms_position_error_m"])


def test_env_tolerances_do_not_change_the_episode():
    """The environment's looser integrator tolerances (RTOL, ATOL) against the model's own:
    200 random actions (20 s), the pose within 0.1 mm and 0.1 mrad (measured 33 µm)."""
    pytest.importorskip("gymnasium")
    from skidsteer.control.env import SkidSteerEnv

    a, b = SkidSteerEnv(duration=30.0), SkidSteerEnv(duration=30.0, rtol=1e-6, atol=1e-9)
    a.reset(seed=5)
    b.reset(seed=5)
    rng = np.random.default_rng(1)
    for _ in range(200):
        act = rng.uniform(-1, 1, 2).astype(np.float32)
        a.step(act)
        b.step(act)
    assert np.abs(a._x[:2] - b._x[:2]).max() < 1e-4
    assert abs(a._x[2] - b._x[2]) < 1e-4


def test_training_example_runs_or_skips():
    """examples/train_tracking_policy.py trains a few hundred steps with Stable-Baselines3
    where it is installed, and says it skipped (exit 0) where it is not."""
    import subprocess
    from pathlib import Path

    pytest.importorskip("gymnasium")
    ex = Path(__file__).resolve().parent.parent / "examples" / "train_tracking_policy.py"
    out = subprocess.run([sys.executable, str(ex), "600"], capture_output=True, text=True,
                         check=False,
                         timeout=600)
    assert out.returncode == 0, out.stderr[-2000:]
    assert "skipped" in out.stdout or "return of one episode" in out.stdout
