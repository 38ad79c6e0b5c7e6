"""The compiled backend gives the reference model's trajectories, for every model."""

import numpy as np
import pytest

import skidsteer as ss

pytest.importorskip("numba")


@pytest.mark.parametrize("model,scenario", [
    ("coulomb", "curve"), ("coulomb", "incline"), ("slip", "circle-flat-speed"),
    ("thesis-listing", "listing-incline")])
def test_compiled_rk45_follows_the_reference_step_for_step(p3at, model, scenario):
    ref = ss.simulate(p3at, scenario, model=model, method="RK45")
    got = ss.simulate(p3at, scenario, model=model, method="RK45", backend="compiled")
    # same tableau, error control and initial step: the same steps, so the same number of
    # right-hand-side evaluations, and states equal to accumulated round-off (1e-8: far below
    # rtol 1e-6) at the end; outputs from the same model function, compiled. On the way,
    # 1e-6: a start from rest crosses the stick-limit band (physics.contact, Karnopp's blend,
    # weight slope 1/eps), which amplifies the ulps by which compiled math differs from
    # Python's for as long as the transient lasts (coulomb curve: 2.3e-7 rad/s in wz at
    # t = 0.29 s, decayed to 4e-11 by the end), as test_every_input_mode states.
    assert got.settings["evaluations"] == ref.settings["evaluations"]
    np.testing.assert_allclose(got.states, ref.states, atol=1e-6)
    np.testing.assert_allclose(got.states[-1], ref.states[-1], atol=1e-8)
    for name in ref.outputs:
        # the forces feel the same transient, steeply (a contact force's slope in the slip
        # speed is N mu / eps inside the band): 8.5e-7 relative measured on a 77 N wheel
        # force; 1e-5 leaves a decade for another host's libm, and 1e-6 N at the end
        np.testing.assert_allclose(got.outputs[name], ref.outputs[name], rtol=1e-5,
                                   atol=1e-6, equal_nan=True)
        np.testing.assert_allclose(got.outputs[name][-1], ref.outputs[name][-1], atol=1e-6,
                                   equal_nan=True)
    np.testing.assert_array_equal(got.t, ref.t)


def test_compiled_stiff_method_meets_the_reference(p3at):
    """Under torque and PI drive the slip model's wheel spin is stiff inside the smoothing band:
    the reference runs LSODA, the compiled backend its Rosenbrock method (ROS34PW2). Both to
    rtol 1e-6: the end positions agree within 1 mm (the issue's bound; they differ by the two
    methods' errors, not by step-for-step round-off)."""
    for scenario in ("straight", "curve", "incline"):
        ref = ss.simulate(p3at, scenario, model="slip")
        got = ss.simulate(p3at, scenario, model="slip", method="ROS", backend="compiled")
        assert np.hypot(*(got.plane_xy[-1] - ref.plane_xy[-1])) < 1e-3


def test_every_input_mode_runs_compiled(p3at):
    """Every model and input mode on both backends, each with its default method (compiled:
    RK45, or ROS where the reference is LSODA). Same method: the same steps; states equal to
    1e-6 (the massless wheels' rim-speed root is found to 1e-10 N, and compiled math
    differs from Python's by ulps, which the stick–slip switches of the PI loop amplify to
    1e-7). LSODA against ROS: two stiff methods' errors at rtol 1e-6 over 1 s of ~0.3 m/s
    motion, 1e-5 m (and 5e-5 of the wheel speeds, rad/s, where a spin-up transient falls
    between the two methods' steps)."""
    for inputs in (ss.Hold(), ss.PrescribedSpeed.constant(0.2, 0.4),
                   ss.SpeedCommand.constant(0.3, 0.1),
                   ss.PiecewiseTorque((0.0, 0.5), (0.0, 5.0), (0.0, 5.0))):
        for model in ("coulomb", "slip"):
            kw = {"inputs": inputs, "duration": 1.0, "model": model,
                  "initial": ss.InitialState(vx=0.3)}
            ref = ss.simulate(p3at, **kw)
            same = ref.settings["method"] == "RK45"
            got = ss.simulate(p3at, **kw, backend="compiled", method="RK45" if same else "ROS")
            np.testing.assert_allclose(got.states, ref.states, atol=1e-6 if same else 1e-5,
                                       rtol=1e-7 if same else 5e-5)


def test_bad_method_is_a_parameter_error(p3at):
    with pytest.raises(ss.ParameterError, match="method"):
        ss.simulate(p3at, "curve", method="LSODA", backend="compiled")


@pytest.mark.parametrize("name", sorted(ss.SCENARIOS))
def test_compiled_and_reference_agree_on_every_built_in_scenario(p3at, name):
    """Issue 10: on every built-in scenario, for every model that takes its inputs, the
    compiled backend (its default method: RK45, or ROS where scipy's default is LSODA) and
    the scipy reference end within 1 mm of each other (the issue's bound; where the methods
    are the same they agree to round-off)."""
    sc = ss.SCENARIOS[name]
    for model in ss.MODELS:
        if sc.inputs.mode not in ss.MODELS[model].modes:
            continue
        if model == "body3d" or not sc.terrain.is_plane:
            continue  # body3d's two backends: tests/test_body3d.py (plain Python takes minutes)
        if model == "thesis-listing" and name in ("straight", "curve"):
            continue  # 8 million evaluations of sign chatter (tests/test_integrate.py)
        ref = ss.simulate(p3at, name, model=model, max_evaluations=2_000_000)
        got = ss.simulate(p3at, name, model=model, backend="compiled",
                          max_evaluations=2_000_000)
        assert np.hypot(*(got.plane_xy[-1] - ref.plane_xy[-1])) < 1e-3, (model, name)


def test_a_switch_where_the_output_grid_rounds_past_it_runs_on_every_backend(p3at):
    """A rim-speed switch at 0.7 s, where the output grid's 0.01 · 70 is 0.7000000000000001:
    every backend and method runs (scipy's solve_ivp used to refuse the segment's samples as
    outside its span) and returns the 201 samples of the grid, the switch one of them. The
    end positions agree within 1e-5 m: different methods at rtol 1e-6 over 0.6 m of travel
    (the same method on both backends agrees to round-off)."""
    inputs = ss.PrescribedSpeed((0.0, 0.7), (0.2, 0.4), (0.4, 0.2))
    ends = []
    for backend, method in (("scipy", "LSODA"), ("scipy", "RK45"), ("compiled", "RK45"),
                            ("compiled", "ROS")):
        tr = ss.simulate(p3at, inputs=inputs, duration=2.0, model="slip", backend=backend,
                         method=method)
        assert len(tr.t) == 201 and 0.7 in tr.t and np.diff(tr.t).min() > 0.005
        ends.append(tr.plane_xy[-1])
    assert np.ptp(np.array(ends), axis=0).max() < 1e-5


def test_both_backends_sample_one_grid_with_the_switches_added(p3at):
    """Switches off the output grid (0.35 s and 1.234 s, output_dt 0.1 s): every backend
    samples the run's grid ``0, 0.1, …`` plus the switch times, bit for bit the same times
    (the fixed-step RK4 of both backends already did).
    The scipy backend used to restart the grid at each switch (0.35, 0.45, …), so its
    samples could not be compared with the compiled backend's one to one."""
    inputs = ss.PrescribedSpeed((0.0, 0.35, 1.234), (0.2, 0.4, 0.1), (0.4, 0.2, 0.3))
    want = np.sort(np.concatenate([0.1 * np.arange(21), [0.35, 1.234]]))
    for backend, method in (("scipy", "RK45"), ("scipy", "LSODA"), ("compiled", "RK45"),
                            ("compiled", "ROS")):
        tr = ss.simulate(p3at, inputs=inputs, duration=2.0, model="slip", backend=backend,
                         method=method, output_dt=0.1)
        # the grid is 0.1·k (time_grid's own products), so compare to those within 1 ulp
        np.testing.assert_allclose(tr.t, want, rtol=0, atol=1e-15), (backend, method)
        assert np.array_equal(tr.t, ss.simulate(
            p3at, inputs=inputs, duration=2.0, model="slip", backend="compiled",
            output_dt=0.1).t), (backend, method)


def test_the_compiled_derivative_refuses_a_state_of_another_length(p3at):
    """Compiled code checks no bounds: a state or output array of the wrong length (the slip
    model's 10 states of before its dig-in) must be refused, not written past."""
    from skidsteer import models
    from skidsteer.backends import compiled

    m = models.get("slip")
    ctx = compiled.context(ss.ConstantTorque(1.0, 2.0), m.params(p3at, ss.FLAT))
    d = compiled.kernels(m).derivative
    n = len(m.state_names)
    assert d(0.0, np.zeros(n), np.zeros(n), ctx)
    assert not d(0.0, np.zeros(n - 2), np.zeros(n - 2), ctx)
    assert not d(0.0, np.zeros(n), np.zeros(n - 2), ctx)
