"""The compiled single-run path gives the reference model's trajectories."""

import numpy as np
import pytest

import skidsteer as ss

pytest.importorskip("numba")
from skidsteer import fast


def test_compiled_rk45_follows_the_reference_step_for_step(p3at):
    ref = ss.simulate(p3at, "curve")
    got = fast.simulate_fast(p3at, "curve")
    # same tableau, error control and initial step: the same steps, so the same number of
    # right-hand-side evaluations, and states equal to round-off (1e-9: far below rtol 1e-6)
    assert got.settings["evaluations"] == ref.settings["evaluations"]
    np.testing.assert_allclose(got.states, ref.states, atol=1e-9)
    for name in ref.outputs:  # outputs from the same model function, compiled
        np.testing.assert_allclose(got.outputs[name], ref.outputs[name], atol=1e-6)
    np.testing.assert_array_equal(got.t, ref.t)


def test_compiled_rk4_matches_the_reference_rk4(p3at):
    ref = ss.simulate(p3at, "curve", method="RK4", dt=2e-3)
    got = fast.simulate_fast(p3at, "curve", method="RK4", dt=2e-3)
    # same step rule and arithmetic order: equal to round-off accumulated over 2500 steps
    np.testing.assert_allclose(got.states, ref.states, atol=1e-9)


def test_piecewise_inputs_hold_and_liftoff_events(p3at):
    v = p3at.with_changes(**{"drive.max_side_torque": 30.0, "geometry.cg_height": 0.35,
                             "drive.no_load_speed": float("inf")})
    inputs = ss.PiecewiseTorque((0.0, 0.5), (0.0, 15.0), (0.0, 15.0))
    ref = ss.simulate(v, inputs=inputs, duration=1.0)
    got = fast.simulate_fast(v, inputs=inputs, duration=1.0)
    np.testing.assert_allclose(got.states, ref.states, atol=1e-8)  # round-off, see above
    assert [e.detail for e in got.events] == [e.detail for e in ref.events]
    held = {"inputs": ss.Hold(), "duration": 2.0,
            "initial": ss.InitialState(vx=1.0, yaw_rate=1.0)}
    np.testing.assert_allclose(fast.simulate_fast(p3at, **held).states,
                               ss.simulate(p3at, **held).states, atol=1e-8)


def test_bad_method_is_a_parameter_error(p3at):
    with pytest.raises(ss.ParameterError, match="method"):
        fast.simulate_fast(p3at, "curve", method="LSODA")


def test_simulate_backend_compiled_is_the_fast_path(p3at):
    ref = ss.simulate(p3at, "curve")
    fast_tr = ss.simulate(p3at, "curve", backend="compiled")
    assert fast_tr.settings["kernel"] == "numba"
    np.testing.assert_allclose(fast_tr.states, ref.states, atol=1e-9)  # same RK45 steps
    with pytest.raises(ss.ParameterError, match="compiled"):
        ss.simulate(p3at, "curve", backend="compiled", model="slip")
