"""Batched runs are the compiled single runs of the same vehicles, for every batch model."""

import numpy as np
import pytest

import skidsteer as ss

pytest.importorskip("numba")
from skidsteer import batch


@pytest.mark.parametrize("model", ["coulomb", "slip"])
def test_batched_end_positions_match_single_runs(p3at, model):
    mu = np.array([0.48, 0.52])
    h = np.array([0.2, 0.24])
    res = batch.simulate_batch(p3at, "curve", {"tyre.friction_coefficient": mu,
                                               "geometry.cg_height": h}, model=model)
    for i in range(2):
        v = p3at.with_changes(**{"tyre.friction_coefficient": mu[i], "geometry.cg_height": h[i]})
        ref = ss.simulate(v, "curve", model=model, method="RK45", backend="compiled")
        # a batch run is the single compiled run of its vehicle, step for step: the same
        # kernel on the same numbers, so equal to the last bit (1e-12 m: a margin for nothing;
        # a row given another row's parameters is off by mm). That the compiled run follows
        # scipy's RK45 is test_fast.py's check.
        assert np.hypot(*(res.end_states[i, :2] - ref.plane_xy[-1])) < 1e-12
    assert np.ptp(res.end_states[:, 0]) > 1e-3  # the parameters really changed the runs


def test_batched_input_schedules_of_every_mode(p3at):
    schedules = [ss.PrescribedSpeed.constant(0.2, 0.4), ss.SpeedCommand.constant(0.3, 0.1)]
    for s in schedules:
        res = batch.simulate_batch(p3at, inputs=[s, s], duration=2.0, model="slip",
                                   trajectories=True)
        ref = ss.simulate(p3at, inputs=s, duration=2.0, model="slip", method="RK45",
                          backend="compiled")
        # the single compiled run, step for step (as above): equal to the last bit
        np.testing.assert_allclose(res.states[0], ref.states, rtol=0, atol=1e-12)


def test_rk4_step_too_large_is_refused_not_wrong(p3at):
    """Beyond the accuracy bound the guard refuses the run (issue 10: never silently
    wrong); at a small step the same batch runs, within 1 mm (the issue's bound) of a
    tight-tolerance reference. (On the curve, whose stick–slip switches and sliding contacts
    RK4's local error never resolves to rtol 1e-6, it refuses every step: use RK45 there.)"""
    refused = batch.simulate_batch(p3at, "straight", {"mass.mass": [35.8]}, method="RK4",
                                   dt=0.02)
    assert refused.status.tolist() == ["failed"]
    assert "step too large" in refused.reasons[0]
    assert np.isnan(refused.end_states).all() and np.isnan(refused.distance[0])
    ok = batch.simulate_batch(p3at, "straight", {"mass.mass": [35.8]}, method="RK4", dt=0.002)
    ref = ss.simulate(p3at.with_changes(**{"mass.mass": 35.8}), "straight", method="RK45",
                      rtol=1e-10, atol=1e-12)
    assert np.hypot(*(ok.end_states[0, :2] - ref.plane_xy[-1])) < 1e-3


def test_unknown_parameter_is_rejected(p3at):
    with pytest.raises(ss.ParameterError, match="mass.inertia"):
        batch.simulate_batch(p3at, "curve", {"mass.inertia": [1.0]})
    with pytest.raises(ss.ParameterError, match="positive"):
        batch.simulate_batch(p3at, "curve", {"mass.mass": [12.0, -1.0]})


def test_progress_counts_every_run_once(p3at):
    calls: list[tuple[int, int]] = []
    res = batch.simulate_batch(p3at, "curve", {"mass.mass": [11.5, 12.0, 12.5]}, duration=0.5,
                               progress=lambda d, t: calls.append((d, t)), progress_every=1e-3)
    assert calls[-1] == (3, 3) and res.end_states.shape[0] == 3
    assert all(0 <= d <= 3 and t == 3 for d, t in calls)
    assert [d for d, _ in calls] == sorted(d for d, _ in calls)


def test_a_batch_survives_its_worst_run(p3at):
    """Issue 25: one run that stalls must not cost the others. Three coulomb runs on the
    flat, 1 s: two held at rest (44 evaluations each: torques within the friction of the
    parked robot) and one driven straight (140 evaluations since the 2026-12-24 contact law;
    116 before), under a cap of 60: the driven run is marked stalled with its reason and NaN,
    the two others are returned as they ran (bit for bit the same as without the cap)."""
    inputs = [ss.ConstantTorque(0.0, 0.0), ss.ConstantTorque(5.0, -5.0),
              ss.ConstantTorque(3.0, 3.0)]
    free = batch.simulate_batch(p3at, inputs=inputs, duration=1.0, model="coulomb")
    assert free.status.tolist() == ["ok"] * 3 and free.evaluations.tolist() == [44, 44, 140]
    capped = batch.simulate_batch(p3at, inputs=inputs, duration=1.0, model="coulomb",
                                  max_evaluations=60)
    assert capped.status.tolist() == ["ok", "ok", "stalled"]
    assert capped.failed.tolist() == [2]
    assert "cap 60" in capped.reasons[2] and capped.reasons[0] == ""
    assert np.isnan(capped.end_states[2]).all() and np.isnan(capped.distance[2])
    np.testing.assert_array_equal(capped.end_states[:2], free.end_states[:2])
    cols = capped.columns()
    assert cols["status"].tolist() == ["ok", "ok", "stalled"]


# Seven of the eight runs of `benchmarks/batch_10k.py --seeds 10` (seeds 7-16, 2026-12-24)
# that ended more than 1 mm from the reference at the former setting rtol 9e-6, atol 1e-9
# (the eighth, seed 15's second, the benchmark does not name): spins on a 9-15° slope,
# one side driven forward, the other backward, whose end position depends on the state
# half a second in by up to ~500 m per rad of heading (measured on the first by perturbing
# the reference: the robot passes near the point where its backward-driven side breaks
# loose; still 221 m/rad at a tenth of the smoothing band), so step errors each held to the
# tolerance add up to millimetres at the end (docs/notes/2026-12-24-batch-1mm-tolerances.md).
# (slope_deg, heading_rad, left_Nm, right_Nm), in the benchmark's draw's own digits;
# seed/group/run in the comments.
SENSITIVE_SPINS = [
    (14.14538779049565, -2.368737873313975, 7.818647031826787, -6.7839179297104035),  # 9/2/735
    (9.53434259259932, -2.9118034822848387, 6.121614232795661, -7.4452528173200605),  # 9/3/1534
    (10.36497208810035, -1.2913786684619495, -6.128337632139498, 6.337498463602959),  # 13/3/282
    (12.971963805248798, 2.2324315414250684, -6.807206698097378, 6.258312415600965),  # 13/0/276
    (10.13921119262924, -0.6929494535259506, -5.78216754453886, 6.055143733659456),  # 10/4/1243
    (10.391150519477286, 1.984337433702616, 6.278372622272791, -7.960762669392402),  # 15/0/406
    (14.601906390379206, -2.953745130943667, -6.909003122908368, 6.303715924386248),  # 16/1/794
]
BATCH_10K_TOLERANCES = (2e-7, 2e-7)
"""The 10,000-run batch's ROS rtol, atol (benchmarks/batch_10k.py, docs/performance.md)."""


@pytest.mark.parametrize("slope, heading, left, right", SENSITIVE_SPINS)
def test_slip_batch_sensitive_spins_within_1mm(p3at, slope, heading, left, right):
    def end(rtol, atol):
        r = batch.simulate_batch(p3at, inputs=[ss.ConstantTorque(left, right)], duration=5.0,
                                 model="slip", method="ROS", rtol=rtol, atol=atol,
                                 terrain=ss.Plane.from_degrees(slope),
                                 initial=ss.InitialState(heading=heading),
                                 max_evaluations=2_000_000)
        assert r.status[0] == "ok", r.reasons[0]
        return r.end_states[0, :2]

    ref = end(1e-10, 1e-12)
    # the reference's own error: against rtol 1e-9 it moves 0.00007-0.0010 mm on these runs;
    # 0.05 mm keeps it 20 times under the bound below
    assert np.hypot(*(end(1e-9, 1e-11) - ref)) < 5e-5
    # the bound, 1 mm; at the batch's tolerances these runs end 0.07-0.37 mm off
    assert np.hypot(*(end(*BATCH_10K_TOLERANCES) - ref)) < 1e-3
    # and they are still the hard runs they were, 1.005-4.30 mm off at the former 9e-6, 1e-9
    # (0.8 mm, not 1: the amplification that makes them hard also amplifies the round-off by
    # which another CPU or numba may differ; a run grown benign would test nothing)
    assert np.hypot(*(end(9e-6, 1e-9) - ref)) > 8e-4
