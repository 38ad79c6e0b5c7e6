"""Interfaces of issue 12: linearize (against finite differences), the CasADi MPC, the
python-control and CasADi exports, and the Gymnasium environment."""

import math

import numpy as np
import pytest

from skidsteer.control import Plant, run_closed_loop, time_parametrise
from skidsteer.control import paths as P
from skidsteer.physics.drive import SpeedCommand
from skidsteer.scenarios import InitialState
from skidsteer.simulate import simulate
from skidsteer.vehicle import pioneer3at

ca = pytest.importorskip("casadi")
V = pioneer3at()


def _fd(f, x, u, h=1e-6):
    """Forward differences of a numeric f(x, u) (independent of linearize's route)."""
    f0 = f(x, u)
    a = np.column_stack([(f(x + h * e, u) - f0) / h for e in np.eye(len(x))])
    b = np.column_stack([(f(x, u + h * e) - f0) / h for e in np.eye(2)])
    return a, b


def test_linearize_internal_models_against_finite_differences():
    from skidsteer.control.linearize import linearize
    from skidsteer.control.mpc import build_internal_model

    cases = {"unicycle": ([0.2, -0.1, 0.7], {}), "icr": ([0.2, -0.1, 0.7], {"chi": 1.5,
                                                                          "x_icr": -0.02}),
             "dynamic": ([0.2, -0.1, 0.7, 0.4, 0.01, 0.6, 0.3, 0.55], {})}
    u = np.array([0.3, 0.55])
    for name, (x, kw) in cases.items():
        x = np.array(x)
        a, b = linearize(V, x, u, model=name, **kw)
        f = build_internal_model(name, V, None, kw.get("chi", 1.0), kw.get("x_icr", 0.0))[0]

        def num(xv, uv, f=f):
            return np.array(f(xv, uv)).ravel()

        fa, fb = _fd(num, x, u)
        # forward differences with h = 1e-6 carry O(h · f'') ≈ 1e-6 × (stiffest curvature,
        # about 1e3 for the friction's 2 cm/s band) of error: 1e-3 absolute + 1e-4 relative
        assert np.allclose(a, fa, rtol=1e-4, atol=1e-3), name
        assert np.allclose(b, fb, rtol=1e-4, atol=1e-3), name
    # the unicycle's Jacobians in closed form
    a, b = linearize(V, [0, 0, 0.7], u, model="unicycle")
    v, t = u.mean(), V.geometry.track
    assert a[0, 2] == pytest.approx(-v * math.sin(0.7)) and a[1, 2] == pytest.approx(
        v * math.cos(0.7))
    assert b[2] == pytest.approx([-1 / t, 1 / t])


def test_linearize_slip_model_against_a_directional_difference():
    """The registered model's Jacobian (column-wise Richardson differences of its rhs) must
    predict the rhs's change along a random direction mixing every state and input."""
    from skidsteer.control.linearize import linearize
    from skidsteer.models import slip
    from skidsteer.physics.contact import MODE_CODES
    from skidsteer.physics.terrain import FLAT

    x = np.array([0.0, 0.0, 0.3, 0.4, 0.01, 0.5, 3.5, 4.2, 0.01, 0.02, 0.0, 0.0])  # sliding turn
    u = np.array([0.3, 0.5])
    a, b = linearize(V, x, u, model="slip")
    p = slip.params(V, FLAT)

    def f(xv, uv):
        return np.array(slip.rhs(list(xv), uv[0], uv[1], MODE_CODES["pid"], p)[0])

    rng = np.random.default_rng(1)
    dx, du = rng.standard_normal(len(x)) * 1e-6, rng.standard_normal(2) * 1e-6
    dx[:2] = 0.0  # position does not enter the rhs
    pred = a @ dx + b @ du
    got = f(x + dx, u + du) - f(x - dx, u - du)
    # second-order terms of a 1e-6 step: 1e-3 relative of the largest component
    assert np.allclose(2 * pred, got, rtol=1e-3, atol=1e-3 * np.abs(got).max())


def test_python_control_system_matches_simulate():
    ct = pytest.importorskip("control")
    from skidsteer.control.interfaces import nonlinear_io_system

    sys_ = nonlinear_io_system(V, "slip")
    x0 = np.zeros(10)
    t = np.linspace(0.0, 0.5, 11)
    resp = ct.input_output_response(sys_, t, np.tile([[0.3], [0.5]], (1, len(t))), x0,
                                    solve_ivp_method="BDF",
                                    solve_ivp_kwargs={"rtol": 1e-6, "atol": 1e-9})
    tr = simulate(V, inputs=SpeedCommand.constant(0.3, 0.5), duration=0.5, model="slip",
                  output_dt=0.05)
    # same model and tolerances (python-control's BDF, simulate's LSODA), 0.5 s (the PI loop's spin-up and the first
    # 8 cm): ends within 0.1 mm
    assert tr.plane_xy[-1, 0] > 0.05
    assert np.abs(resp.states[:2, -1] - tr.plane_xy[-1]).max() < 1e-4


@pytest.mark.parametrize("internal", ["unicycle", "icr", "dynamic"])
def test_mpc_converges_on_a_rolling_plant(internal):
    """Every internal model steers the perfect-rolling plant onto a circle from 0.2 m off:
    under 3 cm over the last 2 s of 6 (the icr and dynamic models mispredict a rolling
    plant a little: the icr one assumes χ = 1.2, the dynamic one a 2 cm/s friction band)."""
    from skidsteer.control.mpc import MPC

    ref = time_parametrise(P.circle(1.5), V, 0.4, 6.0)
    mpc = MPC(V, internal_model=internal, chi=1.2 if internal == "icr" else 1.0)
    res = run_closed_loop(mpc, ref, Plant(model="unicycle"), duration=6.0, output_dt=0.1,
                          initial=InitialState(x=-0.1, y=0.15, heading=0.2))
    assert res.position_error[0] > 0.15
    assert res.position_error[res.t > 4.0].max() < 0.03
    # after the first second (cold start 0.2 m off: the dynamic model's first few calls run
    # into IPOPT's 30-iteration cap and return their last iterate, as a real-time MPC must)
    # IPOPT converges on every call
    ok = {"Solve_Succeeded", "Solved_To_Acceptable_Level"}
    assert set(mpc.statuses[10:]) <= ok
    assert len(res.solve_times) == 60 and np.all(res.solve_times >= 0)


def test_casadi_export_rests_and_drives_straight():
    from skidsteer.control.interfaces import casadi_function

    f = casadi_function(V, "dynamic")
    # at rest on flat ground with the rims at rest nothing moves
    assert np.abs(np.array(f(np.zeros(8), np.zeros(2)))).max() < 1e-9
    # driving both rims at 0.3 m/s from rest accelerates the body forwards, not sideways
    x_rims = np.zeros(8)
    x_rims[6:] = 0.3
    xd = np.array(f(x_rims, [0.3, 0.3])).ravel()
    assert xd[3] > 0 and abs(xd[4]) < 1e-9 and abs(xd[5]) < 1e-9


def test_gymnasium_env_passes_the_checker():
    gym = pytest.importorskip("gymnasium")
    from gymnasium.utils.env_checker import check_env

    import skidsteer.control.env  # noqa: F401  (registers the id)

    env = gym.make("skidsteer/SkidSteer-v0", duration=2.0, model="unicycle")
    check_env(env.unwrapped, skip_render_check=True)
    a, _ = env.reset(seed=5)
    b, _ = env.reset(seed=5)
    c, _ = env.reset(seed=6)
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    total, steps, done = 0.0, 0, False
    while not done:
        _, r, term, trunc, _ = env.step(np.array([0.3, 0.3], dtype=np.float32))
        total, steps, done = total + r, steps + 1, term or trunc
    assert steps == 20 and total < 0  # 2 s at 10 Hz; the reward penalises error
