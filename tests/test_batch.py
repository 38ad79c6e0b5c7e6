"""Batched runs agree with single runs of the same parameters."""

import numpy as np
import pytest

import skidsteer as ss

pytest.importorskip("numba")
from skidsteer import batch


def test_batched_end_positions_match_single_runs(p3at):
    mu = np.array([0.48, 0.506, 0.53])
    h = np.array([0.12, 0.15, 0.2])
    res = batch.simulate_batch(p3at, "curve", {"tyre.friction_coefficient": mu,
                                               "geometry.cg_height": h})
    for i in range(3):
        v = p3at.with_changes(**{"tyre.friction_coefficient": mu[i], "geometry.cg_height": h[i]})
        ref = ss.simulate(v, "curve")
        # 1 mm: the batch tolerance (RK4 at 1 ms against adaptive RK45 at rtol 1e-6)
        assert np.hypot(*(res.end_states[i, :2] - ref.plane_xy[-1])) < 1e-3
        assert res.distance[i] == pytest.approx(ref.distance(), abs=1e-3)
    assert np.ptp(res.end_states[:, 0]) > 0.1  # the parameters really changed the runs


def test_batched_input_schedules_and_trajectories(p3at):
    schedules = [ss.ConstantTorque(-5.0, 9.0), ss.PiecewiseTorque((0, 1.0), (3, 0), (3, 6))]
    res = batch.simulate_batch(p3at, inputs=schedules, duration=2.0, trajectories=True)
    for i, s in enumerate(schedules):
        ref = ss.simulate(p3at, inputs=s, duration=2.0, method="RK4", dt=1e-3)
        np.testing.assert_allclose(res.states[i], ref.states, atol=1e-9)  # same RK4 steps
    assert res.t[-1] == pytest.approx(2.0)


def test_unknown_parameter_is_rejected(p3at):
    with pytest.raises(ss.ParameterError, match="mass.ixx"):
        batch.simulate_batch(p3at, "curve", {"mass.ixx": [1.0]})
    with pytest.raises(ss.ParameterError, match="positive"):
        batch.simulate_batch(p3at, "curve", {"mass.mass": [12.0, -1.0]})
